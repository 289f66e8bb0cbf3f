//! Figs. 9-11: the mesh with its supports, bowing and receiving points, and eigenmodes of
//! the full coupled instrument drawn as the deformed mesh in an oblique projection.

use super::plot::{Area, DrawResult, Frame, View, heat, lighten, png, text};
use super::{Figure, FigureError, Number, Progress};
use crate::fem::{Coupling, NodeId, System};
use crate::modal::analysis::Modes;
use crate::modal::report::solve_full;
use crate::model::{ErhuModel, Part, StringId};
use plotters::prelude::*;

/// Colour of each part, in [`Part::ALL`] order.
fn part_color(p: Part) -> RGBColor {
    match p {
        Part::InnerString => RGBColor(31, 119, 180),
        Part::OuterString => RGBColor(214, 39, 40),
        Part::Nut => RGBColor(44, 160, 44),
        Part::Neck => RGBColor(110, 70, 40),
        Part::Pegs => RGBColor(120, 120, 120),
        Part::Skin => RGBColor(222, 196, 140),
        Part::Soundbox => RGBColor(170, 110, 70),
        Part::Bridge => RGBColor(80, 60, 40),
        Part::Suppressor => RGBColor(60, 60, 200),
    }
}

/// A colour dark enough for text on white.
fn darken(c: RGBColor) -> RGBColor {
    let f = |x: u8| (x as f64 * 0.6) as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// What to draw in one panel.
struct Scene<'a> {
    model: &'a ErhuModel,
    view: View,
    /// Only elements whose nodes all lie in this band of global y (m).
    y_band: (f64, f64),
    /// Node displacements (m), already scaled for display.
    disp: Option<&'a [[f64; 3]]>,
    /// Node colour values in 0-1 (displacement magnitude); part colours if None.
    shade: Option<&'a [f64]>,
    /// Opacity of the shells (below 1 shows the neck and supports behind them).
    opacity: f64,
}

enum Prim {
    Quad([(i32, i32); 4], RGBColor),
    Line((i32, i32), (i32, i32), RGBColor, u32),
}

impl Scene<'_> {
    fn position(&self, n: NodeId) -> [f64; 3] {
        let p = self.model.mesh.nodes[n];
        match self.disp {
            Some(d) => [p[0] + d[n][0], p[1] + d[n][1], p[2] + d[n][2]],
            None => p,
        }
    }

    fn in_band(&self, n: NodeId) -> bool {
        let y = self.model.mesh.nodes[n][1];
        y >= self.y_band.0 && y <= self.y_band.1
    }

    /// Screen bounds of everything drawn (m).
    fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mesh = &self.model.mesh;
        let nodes = mesh
            .beams
            .iter()
            .flat_map(|e| e.nodes.to_vec())
            .chain(mesh.shells.iter().flat_map(|e| e.nodes.to_vec()));
        for n in nodes.filter(|&n| self.in_band(n)) {
            for p in [mesh.nodes[n], self.position(n)] {
                let s = self.view.project(p);
                b = [
                    b[0].min(s[0]),
                    b[1].min(s[1]),
                    b[2].max(s[0]),
                    b[3].max(s[1]),
                ];
            }
        }
        b
    }

    /// Draws the scene into `area`; returns the frame used, for markers.
    fn draw(&self, area: &Area<'_>, top: u32) -> Result<Frame, Box<dyn std::error::Error>> {
        let (w, h) = area.dim_in_pixel();
        let frame = Frame::fit(self.bounds(), (w, h - top), 28);
        let px = |p: [f64; 3]| {
            let (x, y) = frame.px(self.view.project(p));
            (x, y + top as i32)
        };
        let mesh = &self.model.mesh;
        let mut prims: Vec<(f64, Prim)> = Vec::new();
        for e in &mesh.shells {
            if !e.nodes.iter().all(|&n| self.in_band(n)) {
                continue;
            }
            let part = Part::ALL[e.part];
            let color = match self.shade {
                Some(s) => heat(e.nodes.iter().map(|&n| s[n]).sum::<f64>() / 4.0),
                None => lighten(part_color(part), 0.35),
            };
            let depth = e
                .nodes
                .iter()
                .map(|&n| self.view.project(self.position(n))[2])
                .sum::<f64>()
                / 4.0;
            prims.push((
                depth,
                Prim::Quad(e.nodes.map(|n| px(self.position(n))), color),
            ));
        }
        for e in &mesh.beams {
            if !e.nodes.iter().all(|&n| self.in_band(n)) {
                continue;
            }
            let part = Part::ALL[e.part];
            let [a, b] = e.nodes.map(|n| self.position(n));
            let depth = 0.5 * (self.view.project(a)[2] + self.view.project(b)[2]);
            let width = match part {
                Part::Neck => 3,
                _ => 2,
            };
            prims.push((
                depth + 1e-4,
                Prim::Line(px(a), px(b), part_color(part), width),
            ));
        }
        prims.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, p) in prims {
            match p {
                Prim::Quad(pts, c) => {
                    area.draw(&Polygon::new(pts.to_vec(), c.mix(self.opacity).filled()))?;
                    let mut outline = pts.to_vec();
                    outline.push(pts[0]);
                    area.draw(&PathElement::new(
                        outline,
                        RGBColor(90, 80, 70).mix(0.35).stroke_width(1),
                    ))?;
                }
                Prim::Line(a, b, c, wd) => {
                    area.draw(&PathElement::new(vec![a, b], c.stroke_width(wd)))?;
                }
            }
        }
        axes_and_scale(area, &self.view, &frame, (w, h))?;
        Ok(frame)
    }
}

/// A 1-2-5 length (m) near a fifth of `width` metres.
fn nice_length(width: f64) -> f64 {
    let target = width / 5.0;
    let e = 10f64.powf(target.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .rfind(|&l| l <= target)
        .unwrap_or(e)
}

/// The global axes as a triad and a scale bar, bottom left of the panel.
fn axes_and_scale(area: &Area<'_>, view: &View, frame: &Frame, size: (u32, u32)) -> DrawResult {
    let origin = (40, size.1 as i32 - 60);
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let s = view.project(e);
        let tip = (
            origin.0 + (s[0] * 28.0).round() as i32,
            origin.1 - (s[1] * 28.0).round() as i32,
        );
        area.draw(&PathElement::new(vec![origin, tip], BLACK.stroke_width(2)))?;
        text(area, name, (tip.0 + 2, tip.1 - 8), 14, BLACK)?;
    }
    let metres = nice_length((size.0 as f64 - 60.0) / frame.scale());
    let len = (metres * frame.scale()).round() as i32;
    let y = size.1 as i32 - 18;
    let x0 = 20;
    area.draw(&PathElement::new(
        vec![(x0, y), (x0 + len, y)],
        BLACK.stroke_width(3),
    ))?;
    let label = if metres >= 0.01 {
        format!("{:.0} cm", metres * 100.0)
    } else {
        format!("{:.0} mm", metres * 1000.0)
    };
    text(area, &label, (x0 + len + 6, y - 8), 14, BLACK)?;
    Ok(())
}

/// Nodes any element uses.
fn element_nodes(model: &ErhuModel) -> Vec<bool> {
    let mut used = vec![false; model.mesh.nodes.len()];
    for e in &model.mesh.beams {
        e.nodes.iter().for_each(|&n| used[n] = true);
    }
    for e in &model.mesh.shells {
        e.nodes.iter().for_each(|&n| used[n] = true);
    }
    used
}

/// Fig. 9: the mesh, supports, bowing point and receiving point.
pub fn mesh_figure(model: &ErhuModel) -> Result<(Vec<u8>, Figure), FigureError> {
    let mesh = &model.mesh;
    let dims = &model.dimensions;
    let bow = model.string(StringId::Outer).bow;
    let receiver = model.receiving_point;
    let supported: Vec<NodeId> = mesh.supports.iter().map(|s| s.node).collect();
    let apothem = dims.hex_apothem();
    let full = (f64::NEG_INFINITY, f64::INFINITY);
    let body = (-apothem - 1e-3, dims.bowing_height + 0.03);
    let bytes = png(1400, 1000, |root| {
        text(
            root,
            &format!(
                "Fig. 9 analogue: FEM mesh ({}): {} beam elements, {} shell elements, {} supported nodes",
                model.size_name(),
                mesh.beams.len(),
                mesh.shells.len(),
                supported.len()
            ),
            (20, 12),
            22,
            BLACK,
        )?;
        let (left, right) = root.split_horizontally(560);
        for (area, band, label, view) in [
            (&left, full, "(a) whole instrument", View::new(30.0, 15.0)),
            (
                &right,
                body,
                "(b) the body from below: skin, soundbox, bridge, strings",
                View::new(30.0, -25.0),
            ),
        ] {
            let scene = Scene {
                model,
                view,
                y_band: band,
                disp: None,
                shade: None,
                opacity: 0.7,
            };
            let frame = scene.draw(area, 50)?;
            text(area, label, (20, 50), 18, BLACK)?;
            let px = |n: NodeId| {
                let (x, y) = frame.px(view.project(mesh.nodes[n]));
                (x, y + 50)
            };
            let inside = |n: NodeId| {
                let y = mesh.nodes[n][1];
                y >= band.0 && y <= band.1
            };
            for &n in supported.iter().filter(|&&n| inside(n)) {
                let (x, y) = px(n);
                area.draw(&Rectangle::new(
                    [(x - 4, y - 4), (x + 4, y + 4)],
                    RED.filled(),
                ))?;
            }
            if inside(bow) {
                area.draw(&Circle::new(px(bow), 7, GREEN.filled()))?;
                area.draw(&Circle::new(px(bow), 7, BLACK.stroke_width(1)))?;
            }
            if inside(receiver) {
                let (x, y) = px(receiver);
                area.draw(&Polygon::new(
                    vec![(x, y - 9), (x - 8, y + 6), (x + 8, y + 6)],
                    BLUE.filled(),
                ))?;
            }
            // Legend: top right on the whole instrument, bottom right below the body.
            let (w, h) = area.dim_in_pixel();
            let lx = w as i32 - 250;
            let top = if band == full { 0 } else { h as i32 - 200 };
            let area = &area.clone().shrink((0, top), (w, h - top as u32));
            area.draw(&Rectangle::new(
                [(lx - 10, 80), (lx + 235, 170)],
                WHITE.mix(0.9).filled(),
            ))?;
            area.draw(&Rectangle::new(
                [(lx - 10, 80), (lx + 235, 170)],
                BLACK.stroke_width(1),
            ))?;
            area.draw(&Rectangle::new([(lx - 4, 92), (lx + 4, 100)], RED.filled()))?;
            text(area, "clamped (hand, thigh)", (lx + 14, 88), 15, BLACK)?;
            area.draw(&Circle::new((lx, 124), 6, GREEN.filled()))?;
            text(
                area,
                "bowing point (outer string)",
                (lx + 14, 116),
                15,
                BLACK,
            )?;
            area.draw(&Polygon::new(
                vec![(lx, 144), (lx - 7, 157), (lx + 7, 157)],
                BLUE.filled(),
            ))?;
            text(area, "receiving point (skin)", (lx + 14, 144), 15, BLACK)?;
        }
        Ok(())
    })?;
    let used = element_nodes(model);
    let b = mesh.nodes[bow];
    let r = mesh.nodes[receiver];
    let num =
        |key: &str, value: f64, unit: &str, meaning: &str| Number::new(key, value, unit, meaning);
    let figure = Figure {
        file: "fig09_mesh.png".into(),
        caption: format!(
            "The {} mesh in an oblique projection (a: whole, b: the body): beams as lines \
             coloured by part, shells as quads; red squares the clamped nodes (the left hand on \
             the neck, the thigh under the bottom wall), green the bowing point, blue the \
             receiving point.",
            model.size_name()
        ),
        numbers: vec![
            num(
                "fig09.beam_elements",
                mesh.beams.len() as f64,
                "",
                "beam elements",
            ),
            num(
                "fig09.shell_elements",
                mesh.shells.len() as f64,
                "",
                "shell elements",
            ),
            num(
                "fig09.beam_nodes",
                mesh.beam_node_count() as f64,
                "",
                "beam nodes",
            ),
            num(
                "fig09.shell_nodes",
                mesh.shell_node_count() as f64,
                "",
                "shell nodes",
            ),
            num(
                "fig09.nodes_in_elements",
                used.iter().filter(|&&u| u).count() as f64,
                "",
                "distinct nodes used by elements",
            ),
            num(
                "fig09.supported_nodes",
                supported.len() as f64,
                "",
                "clamped nodes",
            ),
            num("fig09.bow_x", b[0], "m", "bowing point x"),
            num("fig09.bow_y", b[1], "m", "bowing point y"),
            num("fig09.bow_z", b[2], "m", "bowing point z"),
            num("fig09.receiver_x", r[0], "m", "receiving point x"),
            num("fig09.receiver_y", r[1], "m", "receiving point y"),
            num("fig09.receiver_z", r[2], "m", "receiving point z"),
        ],
    };
    Ok((bytes, figure))
}

/// The modes of the full instrument and the system they belong to.
pub struct FullModes {
    pub system: System,
    pub modes: Modes,
}

pub fn solve(
    model: &ErhuModel,
    max_hz: f64,
    progress: &mut Progress<'_>,
) -> Result<FullModes, FigureError> {
    let (system, modes) = solve_full(model, Coupling::Eliminated, max_hz, &mut |found, total| {
        progress("mode analysis", found, total.unwrap_or(0))
    })?;
    Ok(FullModes { system, modes })
}

/// Translational displacement of every node in mode `i`.
fn mode_displacement(model: &ErhuModel, fm: &FullModes, i: usize) -> Vec<[f64; 3]> {
    (0..model.mesh.nodes.len())
        .map(|n| {
            [0, 1, 2].map(|k| {
                fm.system
                    .dofs
                    .equation(n, k)
                    .map_or(0.0, |e| fm.modes.shapes[(e, i)])
            })
        })
        .collect()
}

fn norm(u: [f64; 3]) -> f64 {
    (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()
}

/// Modes to draw: for the strings, the first three playing-segment modes of each string
/// (one of each pair of planes: modes of one string within 2% of an earlier pick are
/// skipped), outer first; for the skin, the first six skin-dominated modes.
pub fn pick_modes(model: &ErhuModel, fm: &FullModes) -> (Vec<usize>, Vec<usize>) {
    let mut strings = Vec::new();
    for s in [StringId::Outer, StringId::Inner] {
        let part = s.part().index();
        let playing: std::collections::HashSet<NodeId> =
            model.string(s).playing.iter().copied().collect();
        let string_nodes: std::collections::HashSet<NodeId> = model
            .mesh
            .beams
            .iter()
            .filter(|e| e.part == part)
            .flat_map(|e| e.nodes)
            .collect();
        let mut picked: Vec<usize> = Vec::new();
        for i in 0..fm.modes.len() {
            if picked.len() == 3 {
                break;
            }
            if fm.modes.dominant_part(i) != part {
                continue;
            }
            let u = mode_displacement(model, fm, i);
            let on = |set: &dyn Fn(NodeId) -> bool| -> f64 {
                string_nodes
                    .iter()
                    .filter(|&&n| set(n))
                    .map(|&n| norm(u[n]).powi(2))
                    .sum()
            };
            let share = on(&|n| playing.contains(&n)) / on(&|_| true).max(1e-300);
            let f = fm.modes.frequency_hz(i);
            let twin = picked
                .iter()
                .any(|&j| (fm.modes.frequency_hz(j) / f - 1.0).abs() < 0.02);
            if share > 0.5 && !twin {
                picked.push(i);
            }
        }
        strings.extend(picked);
    }
    let skin = Part::Skin.index();
    let skins = (0..fm.modes.len())
        .filter(|&i| fm.modes.dominant_part(i) == skin)
        .take(6)
        .collect();
    (strings, skins)
}

/// Figs. 10-11: the modes `which` as deformed meshes, one panel each.
pub fn modes_figure(
    model: &ErhuModel,
    fm: &FullModes,
    which: &[usize],
    skin: bool,
) -> Result<(Vec<u8>, Figure), FigureError> {
    let dims = &model.dimensions;
    let apothem = dims.hex_apothem();
    let y_nut = model.mesh.nodes[model.string(StringId::Outer).nut][1];
    let (band, view, file, name) = if skin {
        (
            (-apothem - 1e-3, apothem + 1e-3),
            View::new(25.0, 22.0),
            "fig11_skin_modes.png",
            "Fig. 11 analogue: modes where the python skin dominates",
        )
    } else {
        (
            (-apothem - 1e-3, y_nut + 0.02),
            View::new(35.0, 15.0),
            "fig10_string_modes.png",
            "Fig. 10 analogue: modes where the strings dominate",
        )
    };
    let cols = 3usize;
    let rows = which.len().div_ceil(cols).max(1);
    let (pw, ph) = (440u32, if skin { 440u32 } else { 620u32 });
    let height = 60 + rows as u32 * ph;
    let mut numbers = Vec::new();
    let prefix = if skin { "fig11" } else { "fig10" };
    let bytes = png(pw * cols as u32, height, |root| {
        text(
            root,
            &format!("{name} ({} mesh)", model.size_name()),
            (20, 14),
            22,
            BLACK,
        )?;
        let body = root.margin(50, 0, 0, 0);
        let panels = body.split_evenly((rows, cols));
        let used = element_nodes(model);
        let in_band = |n: usize| {
            let y = model.mesh.nodes[n][1];
            y >= band.0 && y <= band.1
        };
        for (k, &i) in which.iter().enumerate() {
            let area = &panels[k];
            let u = mode_displacement(model, fm, i);
            let umax = (0..u.len())
                .filter(|&n| used[n] && in_band(n))
                .map(|n| norm(u[n]))
                .fold(0.0, f64::max)
                .max(1e-300);
            // Largest displacement drawn as 8% (strings) or 12% (skin) of the view's height.
            let extent = band.1.min(0.6) - band.0;
            let gain = if skin { 0.12 } else { 0.08 } * extent / umax;
            let scaled: Vec<[f64; 3]> = u.iter().map(|v| v.map(|c| c * gain)).collect();
            let shade: Vec<f64> = u.iter().map(|v| norm(*v) / umax).collect();
            let scene = Scene {
                model,
                view,
                y_band: band,
                disp: Some(&scaled),
                shade: Some(&shade),
                opacity: 1.0,
            };
            scene.draw(area, 44)?;
            let part = Part::ALL[fm.modes.dominant_part(i)];
            let share = fm.modes.kinetic[i][part.index()];
            let f = fm.modes.frequency_hz(i);
            text(area, &format!("mode {i}: {f:.1} Hz"), (14, 8), 18, BLACK)?;
            text(
                area,
                &format!("{} {:.0}% of kinetic energy", part.name(), 100.0 * share),
                (14, 28),
                15,
                darken(part_color(part)),
            )?;
            numbers.push(Number::new(
                &format!("{prefix}.mode{i}_hz"),
                f,
                "Hz",
                &format!(
                    "mode {i}, dominated by {} ({:.1}%)",
                    part.name(),
                    100.0 * share
                ),
            ));
            numbers.push(Number::new(
                &format!("{prefix}.mode{i}_share"),
                share,
                "",
                &format!("kinetic-energy share of {} in mode {i}", part.name()),
            ));
        }
        Ok(())
    })?;
    let caption = if skin {
        "Eigenmodes of the full coupled instrument whose kinetic energy is mostly in the \
         skin, drawn as the deformed body (displacement exaggerated; colour: displacement \
         magnitude, white 0 to dark red the mode's maximum); title: frequency and the dominant \
         part's share of kinetic energy."
    } else {
        "Eigenmodes of the full coupled instrument whose kinetic energy is mostly in a \
         string's playing segment (first three of each string, one of each pair of planes), \
         drawn as the deformed mesh from the bottom of the soundbox to just above the nut \
         (displacement exaggerated; colour: displacement magnitude); title: frequency and the \
         dominant part's share of kinetic energy."
    };
    Ok((
        bytes,
        Figure {
            file: file.into(),
            caption: caption.into(),
            numbers,
        },
    ))
}
