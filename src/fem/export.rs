//! Matrix Market export of the assembled system and its DOF map, so other tools can solve
//! the same problem.

use super::assembly::{Sparse, System};
use super::mesh::Mesh;
use std::io::{self, Write};

/// Writes the lower triangle of a symmetric sparse matrix in Matrix Market coordinate format
/// (1-based indices).
pub fn write_matrix_market(out: &mut impl Write, a: &Sparse, comment: &str) -> io::Result<()> {
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    let mut entries = 0usize;
    for j in 0..a.ncols() {
        entries += (cp[j]..cp[j + 1])
            .filter(|&p| ri[p] >= j && v[p] != 0.0)
            .count();
    }
    writeln!(out, "%%MatrixMarket matrix coordinate real symmetric")?;
    for line in comment.lines() {
        writeln!(out, "% {line}")?;
    }
    writeln!(out, "{} {} {}", a.nrows(), a.ncols(), entries)?;
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            if ri[p] >= j && v[p] != 0.0 {
                writeln!(out, "{} {} {:.17e}", ri[p] + 1, j + 1, v[p])?;
            }
        }
    }
    Ok(())
}

/// Writes the DOF map as CSV: one row per equation with its node, DOF name, position and
/// parts. Multiplier rows (Lagrange coupling) are listed with `dof = lambda_<k>`.
pub fn write_dof_map(out: &mut impl Write, mesh: &Mesh, system: &System) -> io::Result<()> {
    const NAMES: [&str; 6] = ["u", "v", "w", "rx", "ry", "rz"];
    let mut parts_of: Vec<Vec<usize>> = vec![Vec::new(); mesh.nodes.len()];
    let beam_nodes = mesh.beams.iter().map(|e| (e.part, &e.nodes[..]));
    let shell_nodes = mesh.shells.iter().map(|e| (e.part, &e.nodes[..]));
    for (part, nodes) in beam_nodes.chain(shell_nodes) {
        for &n in nodes {
            if !parts_of[n].contains(&part) {
                parts_of[n].push(part);
            }
        }
    }
    let mut rows: Vec<(usize, String)> = Vec::new();
    for (node, parts) in parts_of.iter().enumerate() {
        for (k, name) in NAMES.iter().enumerate() {
            if let Some(eq) = system.dofs.equation(node, k) {
                let p = mesh.nodes[node];
                let names: Vec<&str> = parts.iter().map(|&i| mesh.parts[i].as_str()).collect();
                rows.push((
                    eq,
                    format!(
                        "{eq},{node},{name},{:e},{:e},{:e},{}",
                        p[0],
                        p[1],
                        p[2],
                        names.join("|")
                    ),
                ));
            }
        }
    }
    // Merged (eliminated) nodes share equations: list each equation once, lowest node first.
    rows.sort_by_key(|r| r.0);
    rows.dedup_by_key(|r| r.0);
    writeln!(out, "equation,node,dof,x,y,z,parts")?;
    for (_, line) in rows {
        writeln!(out, "{line}")?;
    }
    for (k, _) in system.dofs.ties.iter().enumerate() {
        writeln!(out, "{},,lambda_{k},,,,", system.dofs.n_displacement + k)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    #[test]
    fn matrix_market_lists_the_lower_triangle_one_based() {
        let a = Sparse::try_new_from_triplets(
            2,
            2,
            &[
                Triplet::new(0, 0, 2.0),
                Triplet::new(1, 0, -1.0),
                Triplet::new(0, 1, -1.0),
                Triplet::new(1, 1, 3.0),
            ],
        )
        .unwrap();
        let mut buf = Vec::new();
        write_matrix_market(&mut buf, &a, "test").unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "%%MatrixMarket matrix coordinate real symmetric");
        assert_eq!(lines[2], "2 2 3");
        assert!(lines[3].starts_with("1 1 2.0"));
        assert!(lines[4].starts_with("2 1 -1.0"));
        assert!(lines[5].starts_with("2 2 3.0"));
    }
}
