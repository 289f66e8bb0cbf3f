//! The radiation problem of eqs. 2-4 at one frequency: given the normal velocity of a thin
//! obstacle's surface, the jump of the velocity potential across it, then the pressure
//! anywhere in the air and the force the air exerts back on the surface.
//!
//! Conventions: time dependence `e^{jωt}`, particle velocity `v = ∇φ`, pressure
//! `p = −ρ ∂φ/∂t = −jωρ φ`, the jump `μ = φ₊ − φ₋` taken across the grid's normal (from its
//! back to its front). The paper writes `v = −∇φ`; only the sign of `φ` differs.

use super::air::Air;
use super::band::{BandError, BandOperator};
use super::double_layer;
use super::hypersingular;
use super::quadrature::TriangleRule;
use super::space::LinearSpace;
use super::symmetry::SymmetricLu;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::{PartialPivLu, ShapeCore, Solve};
use faer::matrix_free::bicgstab::{BicgParams, bicgstab, bicgstab_scratch};
use faer::matrix_free::{IdentityPrecond, InitialGuessStatus, LinOp, Precond};
use faer::{Mat, MatMut, MatRef, Par, c64};
use nalgebra::Vector3;
use std::f64::consts::TAU;
use std::sync::Arc;

/// Why a radiation problem cannot be posed or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RadiationError {
    #[error("frequency {0} Hz is not a positive finite number")]
    Frequency(f64),
    #[error("the surface has no free nodes to carry a jump (it is all rim)")]
    NoUnknowns,
    #[error(
        "the receiver at {point:?} m is {distance:.2e} m from the surface: on it, not in the air"
    )]
    OnSurface { point: [f64; 3], distance: f64 },
    #[error("the receiver at {0:?} m is not finite")]
    NotFinite([f64; 3]),
    #[error("{got} velocities given for a surface of {nodes} nodes")]
    VelocityCount { got: usize, nodes: usize },
    #[error("the BEM solution is not finite at {0} Hz (a singular system)")]
    Singular(f64),
    #[error("a factorisation of {got} unknowns given for a surface of {want}")]
    FactorSize { got: usize, want: usize },
    #[error("an operator made on another surface ({got} unknowns) given for one of {want}")]
    OtherSurface { got: usize, want: usize },
    #[error(transparent)]
    Band(#[from] BandError),
}

/// The jump of the potential, one coefficient per free node.
#[derive(Clone, Debug)]
pub struct Jump(pub Vec<c64>);

/// A shared factorisation of `W(k)`, block by block of the surface's symmetry.
pub type Factor = Arc<SymmetricLu>;

/// How a frequency's BEM system is solved.
enum Solver {
    /// By the LU of its own `W(k)`.
    Own(Factor),
    /// By BiCGSTAB on each block of `W(k)`, right-preconditioned by the LU of the block at
    /// a nearby frequency (a few steps where a factorisation costs hundreds:
    /// `examples/field_iterative.rs`).
    Nearby {
        blocks: Vec<Mat<c64>>,
        nearby: Factor,
    },
}

impl Solver {
    /// `W(k)⁻¹ rhs`, column by column.
    fn solve_columns(&self, space: &LinearSpace, rhs: &Mat<c64>) -> Mat<c64> {
        match self {
            Solver::Own(lu) => lu.solve(rhs.as_ref()),
            Solver::Nearby { blocks, nearby } => {
                let symmetry = space.symmetry();
                let parts: Vec<Mat<c64>> = symmetry
                    .project(rhs.as_ref())
                    .iter()
                    .zip(blocks)
                    .zip(nearby.blocks())
                    .map(|((part, block), lu)| iterative_solve(block, lu, part))
                    .collect();
                symmetry.expand(&parts)
            }
        }
    }
}

/// Relative residual the iterative solve stops at: its error against the LU's is then a
/// few times 1e-12 (measured), far below what any use of the jump resolves.
const ITERATIVE_TOLERANCE: f64 = 1e-12;
/// Steps after which it gives up for a factorisation of its own (it takes 2-11).
const ITERATIVE_STEPS: usize = 100;

/// `W⁻¹` at a nearby frequency, by its LU: the iterative solve's preconditioner.
#[derive(Debug)]
pub struct NearbyPreconditioner<'f>(pub &'f PartialPivLu<c64>);

impl LinOp<c64> for NearbyPreconditioner<'_> {
    fn apply_scratch(&self, _: usize, _: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.0.nrows()
    }
    fn ncols(&self) -> usize {
        self.0.ncols()
    }
    fn apply(&self, out: MatMut<'_, c64>, rhs: MatRef<'_, c64>, _: Par, _: &mut MemStack) {
        { out }.copy_from(self.0.solve(rhs));
    }
    fn conj_apply(&self, out: MatMut<'_, c64>, rhs: MatRef<'_, c64>, _: Par, _: &mut MemStack) {
        let conjugated = rhs.conjugate().to_owned();
        { out }.copy_from(self.0.solve(&conjugated).conjugate());
    }
}

impl Precond<c64> for NearbyPreconditioner<'_> {}

/// An error unless `frequency` is one and `factor` was made for `space`'s unknowns and
/// symmetry.
fn check_factor(
    space: &LinearSpace,
    frequency: f64,
    factor: &SymmetricLu,
) -> Result<(), RadiationError> {
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(RadiationError::Frequency(frequency));
    }
    if !factor.symmetry().matches(space.symmetry()) {
        return Err(RadiationError::FactorSize {
            got: factor.dofs(),
            want: space.dofs(),
        });
    }
    Ok(())
}

/// An error unless `operator` was made on a surface of `space`'s unknowns and symmetry.
fn check_operator(space: &LinearSpace, operator: &BandOperator) -> Result<(), RadiationError> {
    if !operator.symmetry().matches(space.symmetry()) {
        return Err(RadiationError::OtherSurface {
            got: operator.symmetry().dofs(),
            want: space.dofs(),
        });
    }
    Ok(())
}

/// `matrix⁻¹ rhs` by BiCGSTAB, right-preconditioned by `nearby`, the LU of a matrix near it;
/// by a factorisation of its own should the iteration fail.
fn iterative_solve(matrix: &Mat<c64>, nearby: &PartialPivLu<c64>, rhs: &Mat<c64>) -> Mat<c64> {
    let n = matrix.nrows();
    // faer 0.24 leaves the first residual uninitialised when told the initial guess is
    // zero: it starts from an explicit zero instead.
    let mut x = Mat::<c64>::zeros(n, rhs.ncols());
    if n == 0 {
        return x;
    }
    let preconditioner = NearbyPreconditioner(nearby);
    let identity = IdentityPrecond { dim: n };
    let params = BicgParams {
        initial_guess: InitialGuessStatus::MaybeNonZero,
        rel_tolerance: ITERATIVE_TOLERANCE,
        max_iters: ITERATIVE_STEPS,
        ..Default::default()
    };
    let scratch = bicgstab_scratch(&identity, &preconditioner, matrix, rhs.ncols(), Par::Seq);
    let solved = bicgstab(
        x.as_mut(),
        &identity,
        &preconditioner,
        matrix,
        rhs.as_ref(),
        params,
        |_| {},
        Par::Seq,
        MemStack::new(&mut MemBuffer::new(scratch)),
    );
    match solved {
        Ok(_) => x,
        // Not reached in any band measured; a factorisation of its own then.
        Err(_) => matrix.partial_piv_lu().solve(rhs),
    }
}

/// One frequency's BEM system, ready to solve.
pub struct Radiation<'a> {
    space: &'a LinearSpace,
    air: Air,
    frequency: f64,
    k: f64,
    solver: Solver,
}

impl<'a> Radiation<'a> {
    /// Assembles and factorises `W(k)`.
    pub fn new(space: &'a LinearSpace, air: Air, frequency: f64) -> Result<Self, RadiationError> {
        if !(frequency.is_finite() && frequency > 0.0) {
            return Err(RadiationError::Frequency(frequency));
        }
        if space.dofs() == 0 {
            return Err(RadiationError::NoUnknowns);
        }
        let k = air.wavenumber(frequency);
        let symmetry = space.symmetry();
        let columns = hypersingular::assemble_columns_many(
            space,
            &[k],
            &symmetry.representatives(),
            &|| false,
            &mut |_, _| {},
        )
        .expect("an assembly nobody cancels")
        .remove(0);
        let blocks = symmetry.fold(columns.as_ref());
        let lu = Arc::new(SymmetricLu::new(symmetry.clone(), &blocks));
        Ok(Self {
            space,
            air,
            frequency,
            k,
            solver: Solver::Own(lu),
        })
    }

    /// The problem at `frequency` on `space` with `W(k)` interpolated from `operator` (made
    /// on the same surface, its band holding `k`), then factorised.
    pub fn interpolated(
        space: &'a LinearSpace,
        air: Air,
        frequency: f64,
        operator: &BandOperator,
    ) -> Result<Self, RadiationError> {
        // Checked before the factorisation, which `with_factor` checks after.
        if !(frequency.is_finite() && frequency > 0.0) {
            return Err(RadiationError::Frequency(frequency));
        }
        check_operator(space, operator)?;
        let blocks = operator.folded(air.wavenumber(frequency))?;
        let lu = SymmetricLu::new(space.symmetry().clone(), &blocks);
        Self::with_factor(space, air, frequency, Arc::new(lu))
    }

    /// The problem at `frequency` on `space` from a factorisation of its `W(k)` made before
    /// ([`Radiation::factor`]): the matrix depends on the surface, the air and the
    /// frequency alone, so a new structure on the same surface needs no assembly.
    pub fn with_factor(
        space: &'a LinearSpace,
        air: Air,
        frequency: f64,
        lu: Factor,
    ) -> Result<Self, RadiationError> {
        check_factor(space, frequency, &lu)?;
        Ok(Self {
            space,
            air,
            frequency,
            k: air.wavenumber(frequency),
            solver: Solver::Own(lu),
        })
    }

    /// The problem at `frequency` on `space` with `W(k)` interpolated from `operator` and
    /// solved iteratively, preconditioned by `nearby`, the factorisation of `W` at a nearby
    /// frequency (one a sweep kept): no factorisation of its own unless the iteration fails.
    pub fn nearby(
        space: &'a LinearSpace,
        air: Air,
        frequency: f64,
        operator: &BandOperator,
        nearby: Factor,
    ) -> Result<Self, RadiationError> {
        check_factor(space, frequency, &nearby)?;
        let k = air.wavenumber(frequency);
        check_operator(space, operator)?;
        let blocks = operator.folded(k)?;
        Ok(Self {
            space,
            air,
            frequency,
            k,
            solver: Solver::Nearby { blocks, nearby },
        })
    }

    /// The factorisation of `W(k)`, to be shared; none for a system solved iteratively.
    pub fn factor(&self) -> Option<Factor> {
        match &self.solver {
            Solver::Own(lu) => Some(lu.clone()),
            Solver::Nearby { .. } => None,
        }
    }

    /// `W(k)⁻¹ rhs`, column by column.
    pub fn solve_columns(&self, rhs: &Mat<c64>) -> Mat<c64> {
        self.solver.solve_columns(self.space, rhs)
    }

    pub fn wavenumber(&self) -> f64 {
        self.k
    }

    pub fn frequency(&self) -> f64 {
        self.frequency
    }

    pub fn space(&self) -> &LinearSpace {
        self.space
    }

    fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.frequency
    }

    /// Solves `W μ = −(ψ_i, v_n)` for each right-hand side column.
    fn solve(&self, rhs: Mat<c64>) -> Result<Vec<Jump>, RadiationError> {
        let x = self.solve_columns(&rhs);
        let mut out = Vec::with_capacity(x.ncols());
        for c in 0..x.ncols() {
            let col: Vec<c64> = (0..x.nrows()).map(|r| x[(r, c)]).collect();
            if !col.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
                return Err(RadiationError::Singular(self.frequency));
            }
            out.push(Jump(col));
        }
        Ok(out)
    }

    /// The jump for a normal velocity given as a function of the point and the normal.
    pub fn jump_for_normal_velocity(
        &self,
        normal_velocity: impl Fn(Vector3<f64>, Vector3<f64>) -> c64,
    ) -> Result<Jump, RadiationError> {
        let rhs = normal_velocity_load(self.space, normal_velocity);
        Ok(self.solve(rhs)?.remove(0))
    }

    /// The jump when the surface is rigid and a point source of unit strength
    /// (`φ_inc = G(x_s, ·)`) sits at `source`: the scattered field's jump.
    pub fn jump_scattering_point_source(
        &self,
        source: Vector3<f64>,
    ) -> Result<Jump, RadiationError> {
        self.check_receiver(source)?;
        // A rigid surface: the scattered normal velocity cancels ∂φ_inc/∂n, the same kernel
        // (and the same quadrature) as the receiver's row, so the transfer stays reciprocal.
        let e = double_layer::row(self.space, self.k, source);
        let rhs = Mat::<c64>::from_fn(e.len(), 1, |r, _| e[r]);
        Ok(self.solve(rhs)?.remove(0))
    }

    /// An error unless `x` is a finite point off the surface.
    pub fn check_receiver(&self, x: Vector3<f64>) -> Result<(), RadiationError> {
        check_receiver(self.space, x)
    }

    /// The velocity potential at `x` (eq. 2).
    pub fn potential(&self, jump: &Jump, x: Vector3<f64>) -> Result<c64, RadiationError> {
        self.check_receiver(x)?;
        let e = double_layer::row(self.space, self.k, x);
        Ok(e.iter().zip(&jump.0).map(|(a, b)| a * b).sum())
    }

    /// The sound pressure at `x` (Pa): `−jωρ φ`.
    pub fn pressure(&self, jump: &Jump, x: Vector3<f64>) -> Result<c64, RadiationError> {
        Ok(self.potential(jump, x)? * c64::new(0.0, -self.omega() * self.air.density))
    }

    /// `∫ μ f dS` for a weight `f(point, normal)`: the jump's moments.
    pub fn integrate(&self, jump: &Jump, f: impl Fn(Vector3<f64>, Vector3<f64>) -> f64) -> c64 {
        let rule = TriangleRule::DEGREE_5;
        let mut sum = c64::new(0.0, 0.0);
        for (t, tri) in self.space.grid().triangles().iter().enumerate() {
            let dofs = self.space.triangle_dofs(t);
            for (l, w) in rule.points.iter().zip(rule.weights) {
                let mu: c64 = dofs
                    .iter()
                    .zip(l)
                    .filter_map(|(d, li)| d.map(|d| jump.0[d] * *li))
                    .sum();
                sum += mu * (f(tri.point(l), tri.normal) * w * tri.area);
            }
        }
        sum
    }

    /// The pressure jump `p₊ − p₋ = −jωρ μ` pushes the surface toward its back: the force
    /// the air exerts on the surface along `direction` is `jωρ ∫ μ (n·direction) dS`.
    pub fn force_along(&self, jump: &Jump, direction: Vector3<f64>) -> c64 {
        self.integrate(jump, |_, n| n.dot(&direction))
            * c64::new(0.0, self.omega() * self.air.density)
    }
}

/// The right-hand side `−(ψ_i, v_n)` of a normal velocity given as a function of the point
/// and the normal.
fn normal_velocity_load(
    space: &LinearSpace,
    normal_velocity: impl Fn(Vector3<f64>, Vector3<f64>) -> c64,
) -> Mat<c64> {
    let mut rhs = Mat::<c64>::zeros(space.dofs(), 1);
    let rule = TriangleRule::DEGREE_5;
    for (t, tri) in space.grid().triangles().iter().enumerate() {
        let dofs = space.triangle_dofs(t);
        for (l, w) in rule.points.iter().zip(rule.weights) {
            let v = normal_velocity(tri.point(l), tri.normal) * (w * tri.area);
            for (i, d) in dofs.iter().enumerate() {
                if let Some(d) = d {
                    rhs[(*d, 0)] -= v * l[i];
                }
            }
        }
    }
    rhs
}

/// An error unless `x` is a finite point off the surface of `space`.
fn check_receiver(space: &LinearSpace, x: Vector3<f64>) -> Result<(), RadiationError> {
    let point = [x.x, x.y, x.z];
    if !point.iter().all(|c| c.is_finite()) {
        return Err(RadiationError::NotFinite(point));
    }
    let distance = space.grid().distance_to(x);
    if distance < 1e-3 * space.grid().mesh_size() {
        return Err(RadiationError::OnSurface { point, distance });
    }
    Ok(())
}

/// The radiation problem at a complex wavenumber `k` (`Im k > 0`): the field of a decaying
/// mode, `e^{jωt}` with `ω = ck` complex, whose amplitude falls in time as it grows outward
/// (the sound heard at a distance left the body when the mode was louder). `W(k)` is
/// interpolated from a band's operator (its entries are entire in `k`).
pub struct DecayingRadiation<'a> {
    space: &'a LinearSpace,
    air: Air,
    k: c64,
    solver: Solver,
}

impl<'a> DecayingRadiation<'a> {
    /// The problem at `k` on `space`, `W(k)` interpolated from `operator` (made on the same
    /// surface, [`BandOperator::holds_complex`]); solved iteratively, preconditioned by
    /// `nearby` (the factorisation at a real frequency near `Re k`), or factorised.
    pub fn new(
        space: &'a LinearSpace,
        air: Air,
        k: c64,
        operator: &BandOperator,
        nearby: Option<Factor>,
    ) -> Result<Self, RadiationError> {
        if !(k.re.is_finite() && k.im.is_finite() && k.re > 0.0 && k.im >= 0.0) {
            return Err(RadiationError::Frequency(k.re * air.sound_speed / TAU));
        }
        check_operator(space, operator)?;
        let blocks = operator.folded_complex(k)?;
        let solver = match nearby {
            Some(nearby) => {
                check_factor(space, k.re * air.sound_speed / TAU, &nearby)?;
                Solver::Nearby { blocks, nearby }
            }
            None => Solver::Own(Arc::new(SymmetricLu::new(
                space.symmetry().clone(),
                &blocks,
            ))),
        };
        Ok(Self {
            space,
            air,
            k,
            solver,
        })
    }

    /// `W(k)⁻¹ rhs`, column by column; an error if it is not finite (`k` on a resonance).
    pub fn solve_columns(&self, rhs: &Mat<c64>) -> Result<Mat<c64>, RadiationError> {
        let x = self.solver.solve_columns(self.space, rhs);
        if x.col_iter()
            .all(|c| c.iter().all(|v| v.re.is_finite() && v.im.is_finite()))
        {
            Ok(x)
        } else {
            Err(RadiationError::Singular(
                self.k.re * self.air.sound_speed / TAU,
            ))
        }
    }

    /// The jump for a normal velocity given as a function of the point and the normal.
    pub fn jump_for_normal_velocity(
        &self,
        normal_velocity: impl Fn(Vector3<f64>, Vector3<f64>) -> c64,
    ) -> Result<Jump, RadiationError> {
        let x = self.solve_columns(&normal_velocity_load(self.space, normal_velocity))?;
        Ok(Jump(x.col(0).iter().copied().collect()))
    }

    /// The sound pressure at `x`, `−jωρ φ` with the complex `ω`.
    pub fn pressure(&self, jump: &Jump, x: Vector3<f64>) -> Result<c64, RadiationError> {
        check_receiver(self.space, x)?;
        let e = double_layer::row(self.space, self.k, x);
        let phi: c64 = e.iter().zip(&jump.0).map(|(a, b)| a * b).sum();
        let omega = self.k * self.air.sound_speed;
        Ok(phi * c64::new(0.0, -self.air.density) * omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::shapes;

    #[test]
    fn a_nearby_factorisation_preconditions_the_solve_to_the_direct_jump() {
        let air = Air::default();
        for grid in [
            shapes::disk(0.08, 3).unwrap(),
            shapes::sphere(0.07, 2).unwrap(),
        ] {
            let space = LinearSpace::new(grid);
            let band = [0.0, air.wavenumber(3000.0)];
            let op = BandOperator::new(&space, band, &|| false, &mut |_, _| {}).unwrap();
            let velocity =
                |x: Vector3<f64>, n: Vector3<f64>| c64::new(n.z * (1.0 + 3.0 * x.x), 0.0);
            // A tenth apart, as the sweep's frequencies are at most.
            for (kept, asked) in [(1000.0, 1100.0), (2600.0, 2470.0)] {
                let nearby = Radiation::interpolated(&space, air, kept, &op).unwrap();
                let direct = Radiation::interpolated(&space, air, asked, &op).unwrap();
                let iterative =
                    Radiation::nearby(&space, air, asked, &op, nearby.factor().unwrap()).unwrap();
                assert!(iterative.factor().is_none());
                let (a, b) = (
                    direct.jump_for_normal_velocity(velocity).unwrap().0,
                    iterative.jump_for_normal_velocity(velocity).unwrap().0,
                );
                let norm = a.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
                let diff = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).norm_sqr())
                    .sum::<f64>()
                    .sqrt();
                // The iteration's tolerance, 1e-12 of the residual, times the system's
                // condition (measured errors up to 4e-12 on the erhu's surface).
                assert!(diff < 1e-9 * norm, "{asked} Hz: {:e}", diff / norm);
            }
        }
    }
}
