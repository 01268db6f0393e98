//! The convex–concave iteration of one synthesis problem: the program at
//! the current linearisation, its clarabel solve (through
//! [`crate::solve::cone`]), the binding constraints from its duals, and the
//! loop.

#[allow(unused_imports)]
use super::*;

/// The synthesis of one problem: fixed data, the variables' map, the poses.
pub struct Synthesis<'a> {
    problem: &'a TaskProblem,
    opts: SynthesisOptions,
    frozen: Frozen,
    /// Slots of Rb, Rp, S among the free variables.
    slot: [Option<usize>; 3],
    /// Values of Rb, Rp, S at the start (the fixed ones stay there).
    fixed: [f64; 3],
    poses: Vec<TaskPose>,
    delta: f64,
}

struct Solved {
    z: Vec<f64>,
    status: ConeStatus,
    iterations: u32,
    /// clarabel's primal and dual residuals.
    residuals: [f64; 2],
    duals: Vec<(Row, f64)>,
}

impl<'a> Synthesis<'a> {
    /// The synthesis of `problem`.
    pub fn new(problem: &'a TaskProblem, opts: SynthesisOptions) -> Result<Self, SynthesisError> {
        opts.validate()?;
        let frozen = Frozen::new(&problem.platform)?;
        let slot_of = |v: DesignVar| problem.variables.iter().position(|s| s.var == v);
        let slot = [
            slot_of(DesignVar::Rb),
            slot_of(DesignVar::Rp),
            slot_of(DesignVar::Stroke),
        ];
        let fixed = [
            problem.start.get(DesignVar::Rb),
            problem.start.get(DesignVar::Rp),
            problem.start.get(DesignVar::Stroke),
        ];
        let delta = opts.back_off * frozen.limits.l_max;
        Ok(Synthesis {
            problem,
            opts,
            frozen,
            slot,
            fixed,
            poses: problem.task.poses(),
            delta,
        })
    }

    /// The task samples.
    pub fn poses(&self) -> &[TaskPose] {
        &self.poses
    }

    /// `(Rb, Rp, S)` of free values `z`.
    fn rrs(&self, z: &[f64]) -> [f64; 3] {
        std::array::from_fn(|k| self.slot[k].map_or(self.fixed[k], |j| z[j]))
    }

    /// The platform of free values `z`: eq. (2.1) joints with the fixed
    /// angles, `Lmin = C + S`, `Lmax = C + 2S`, the frozen socket directions.
    pub fn platform(&self, z: &[f64]) -> Result<Platform, SynthesisError> {
        let [rb, rp, s] = self.rrs(z);
        let f = &self.frozen;
        let limits = Limits {
            l_min: f.constant + s,
            l_max: f.constant + 2.0 * s,
            ..f.limits
        };
        let mounting = if f.normal {
            MountingSpec::Normal
        } else {
            MountingSpec::Explicit(f.nb, f.np)
        };
        Ok(Platform::new(
            f.name.clone(),
            f.units,
            JointSpec::Generated(Generator {
                rb,
                rp,
                alpha_b: f.alpha_b,
                alpha_p: f.alpha_p,
            }),
            limits,
            mounting,
        )
        .map_err(FileError::from)?)
    }

    /// Leg `i` at pose `k` as `c0 + Σ_j z_j g_j` (eq. 2.3 with eq. 2.1).
    fn affine(&self, k: usize, i: usize) -> (Vector3<f64>, [Vector3<f64>; 3]) {
        let pose = &self.poses[k].pose;
        let ru = pose.rotation * self.frozen.u[i];
        let v = self.frozen.v[i];
        let mut c0 = pose.position;
        let mut g = [Vector3::zeros(); 3];
        for (slot, col, fixed) in [
            (self.slot[0], -v, self.fixed[0]),
            (self.slot[1], ru, self.fixed[1]),
        ] {
            match slot {
                Some(j) => g[j] = col,
                None => c0 += col * fixed,
            }
        }
        (c0, g)
    }

    fn n(&self) -> usize {
        self.problem.variables.len()
    }

    /// The program at linearisation directions `uhat` (`None`: the convex
    /// relaxation without `Lmin`).
    fn program(&self, uhat: Option<&[[Vector3<f64>; 6]]>) -> Program {
        let n = self.n();
        let f = &self.frozen;
        let c = f.constant;
        let d = self.delta;
        let (cb, cp) = (f.limits.theta_b_max.cos(), f.limits.theta_p_max.cos());
        let mut p = Program::default();
        let lin = |g: &[Vector3<f64>; 3], w: &Vector3<f64>, s: f64| -> Vec<(usize, f64)> {
            (0..n)
                .map(|j| (j, -s * w.dot(&g[j])))
                .filter(|x| x.1 != 0.0)
                .collect()
        };
        let comp = |g: &[Vector3<f64>; 3], a: usize, s: f64| -> Vec<(usize, f64)> {
            (0..n)
                .map(|j| (j, -s * g[j][a]))
                .filter(|x| x.1 != 0.0)
                .collect()
        };
        let s_slot = self.slot[2];
        for k in 0..self.poses.len() {
            let r = self.poses[k].pose.rotation;
            for i in 0..6 {
                let (c0, g) = self.affine(k, i);
                if let Some(uh) = uhat {
                    let u = uh[k][i];
                    let mut a = lin(&g, &u, 1.0);
                    let mut b = u.dot(&c0) - c - d;
                    match s_slot {
                        Some(js) => a.push((js, 1.0)),
                        None => b -= self.fixed[2],
                    }
                    p.nonneg.push((a, b, Row::LegMin(k, i)));
                }
                // ‖l‖ ≤ C + 2S − δ
                let (a0, b0) = match s_slot {
                    Some(js) => (vec![(js, -2.0)], c - d),
                    None => (vec![], c + 2.0 * self.fixed[2] - d),
                };
                p.soc.push((
                    [a0, comp(&g, 0, 1.0), comp(&g, 1, 1.0), comp(&g, 2, 1.0)],
                    [b0, c0.x, c0.y, c0.z],
                    Row::LegMax(k, i),
                ));
                for (w, cs, row) in [
                    (f.nb[i], cb, Row::BaseJoint(k, i)),
                    (r * f.np[i], cp, Row::PlateJoint(k, i)),
                ] {
                    p.soc.push((
                        [
                            lin(&g, &w, 1.0),
                            comp(&g, 0, cs),
                            comp(&g, 1, cs),
                            comp(&g, 2, cs),
                        ],
                        [w.dot(&c0) - d, cs * c0.x, cs * c0.y, cs * c0.z],
                        row,
                    ));
                }
            }
        }
        if let Some(gap) = self.problem.joint_gap {
            for (slot, alpha, row) in [
                (self.slot[0], f.alpha_b, Row::GapBase),
                (self.slot[1], f.alpha_p, Row::GapPlate),
            ] {
                if let Some(j) = slot {
                    let kf = 2.0 * alpha.sin().min((std::f64::consts::FRAC_PI_3 - alpha).sin());
                    p.nonneg.push((vec![(j, -kf)], -gap, row));
                }
            }
        }
        for (j, v) in self.problem.variables.iter().enumerate() {
            p.nonneg.push((vec![(j, -1.0)], -v.min, Row::Lower(j)));
            p.nonneg.push((vec![(j, 1.0)], v.max, Row::Upper(j)));
        }
        for (m, l) in self.problem.linear.iter().enumerate() {
            let a = l
                .coefficients
                .iter()
                .enumerate()
                .filter(|x| *x.1 != 0.0)
                .map(|(j, &x)| (j, x))
                .collect();
            p.nonneg.push((a, l.max, Row::Linear(m)));
        }
        p
    }

    /// Solve `p` with clarabel. The status is returned, not judged: the
    /// caller applies its policy (the relaxation looks for infeasibility,
    /// the iterations accept `Solved` and `AlmostSolved`); an accepted
    /// status with a non-finite solution is an error here.
    fn solve(&self, p: &Program, iteration: usize) -> Result<Solved, SynthesisError> {
        let n = self.n();
        let mut am = Triplets::new(0, n);
        let mut b = Vec::new();
        let mut push = |coeffs: &[(usize, f64)], rhs: f64, b: &mut Vec<f64>| {
            let r = b.len();
            for &(j, x) in coeffs {
                am.push(r, j, x);
            }
            b.push(rhs);
        };
        for (a, rhs, _) in &p.nonneg {
            push(a, *rhs, &mut b);
        }
        for (rows, rhs, _) in &p.soc {
            for t in 0..4 {
                push(&rows[t], rhs[t], &mut b);
            }
        }
        am.set_rows(b.len());
        let mut q = vec![0.0; n];
        q[self.problem.objective_index()] = 1.0;
        let mut cones = vec![Cone::NonnegativeConeT(p.nonneg.len())];
        cones.extend(std::iter::repeat_n(Cone::SecondOrderConeT(4), p.soc.len()));
        let fail = |e: ConeError| SynthesisError::Subproblem {
            iteration,
            status: e,
        };
        let sol = cone::solve(
            &Triplets::new(n, n).upper_triangle().map_err(fail)?,
            &q,
            &am.to_csc().map_err(fail)?,
            &b,
            &cones,
            &ConeSettings::with_max_iter(self.opts.subproblem_max_iter),
        )
        .map_err(fail)?;
        let status = sol.status;
        if let Err(e @ ConeError::NonFinite) = sol.accept(StatusPolicy::AcceptAlmostSolved) {
            return Err(fail(e));
        }
        let mut duals = Vec::with_capacity(p.nonneg.len() + p.soc.len());
        let nn = p.nonneg.len();
        for (r, (_, _, row)) in p.nonneg.iter().enumerate() {
            duals.push((*row, sol.z.get(r).copied().unwrap_or(0.0)));
        }
        for (k, (_, _, row)) in p.soc.iter().enumerate() {
            duals.push((*row, sol.z.get(nn + 4 * k).copied().unwrap_or(0.0)));
        }
        Ok(Solved {
            z: sol.x,
            status,
            iterations: sol.iterations,
            residuals: [sol.r_prim, sol.r_dual],
            duals,
        })
    }

    /// The unit leg directions of every task sample at `z`.
    fn directions(&self, z: &[f64]) -> Vec<[Vector3<f64>; 6]> {
        (0..self.poses.len())
            .map(|k| {
                std::array::from_fn(|i| {
                    let (c0, g) = self.affine(k, i);
                    let mut l = c0;
                    for (j, zj) in z.iter().enumerate() {
                        l += g[j] * *zj;
                    }
                    l / l.norm().max(1e-300)
                })
            })
            .collect()
    }

    /// The work estimate's pilot ([`super::work`]): one convex–concave
    /// iteration at the start on the first `k` task samples, as [`run`]
    /// does each iteration (the linearisation, the program, its clarabel
    /// solve and the check of the samples). Its outcome is not used: a
    /// failure is the run's to report.
    ///
    /// [`run`]: Synthesis::run
    pub(super) fn pilot_iteration(
        problem: &TaskProblem,
        opts: SynthesisOptions,
        k: usize,
    ) -> Result<(), SynthesisError> {
        let mut s = Synthesis::new(problem, opts)?;
        s.poses.truncate(k.max(1));
        let z = problem.start_values();
        let uhat = s.directions(&z);
        let solved = s.solve(&s.program(Some(&uhat)), 1)?;
        let p = s.platform(&solved.z).or_else(|_| s.platform(&z))?;
        let _ = Self::verify(&p, &s.poses);
        Ok(())
    }

    /// The check of `platform` at `poses` with the project's checker
    /// ([`verify`]).
    pub fn verify(platform: &Platform, poses: &[TaskPose]) -> Verification {
        verify(platform, poses)
    }

    /// The first task sample failing a leg or joint constraint at `z`.
    fn first_failure(&self, platform: &Platform) -> Option<(usize, String, f64)> {
        first_failure(platform, &self.poses)
    }

    fn binding(&self, s: &Solved, platform: &Platform) -> Vec<Binding> {
        let u = self.problem.platform.units().as_str();
        let obj = self.problem.minimise.var().name();
        let lim = platform.limits();
        let names: Vec<&str> = self
            .problem
            .variables
            .iter()
            .map(|v| v.var.name())
            .collect();
        let mut out = Vec::new();
        for &(row, z) in &s.duals {
            if z.is_nan() || z <= 1e-6 {
                continue;
            }
            let at = |k: usize| Some(self.poses[k].describe());
            let leg_len = |k: usize, i: usize| {
                let (c0, g) = self.affine(k, i);
                let mut l = c0;
                for (j, zj) in s.z.iter().enumerate() {
                    l += g[j] * *zj;
                }
                l.norm()
            };
            let (name, pose, multiplier, unit) = match row {
                Row::LegMax(k, i) => (
                    format!("leg_max[{}]", i + 1),
                    Some(k),
                    z,
                    format!("{obj} per {u} of Lmax at this pose"),
                ),
                Row::LegMin(k, i) => (
                    format!("leg_min[{}]", i + 1),
                    Some(k),
                    z,
                    format!("{obj} per {u} less Lmin at this pose"),
                ),
                Row::BaseJoint(k, i) => (
                    format!("base_joint[{}]", i + 1),
                    Some(k),
                    z * lim.theta_b_max.sin() * leg_len(k, i) * std::f64::consts::PI / 180.0,
                    format!("{obj} per degree of theta_b_max at this pose"),
                ),
                Row::PlateJoint(k, i) => (
                    format!("plate_joint[{}]", i + 1),
                    Some(k),
                    z * lim.theta_p_max.sin() * leg_len(k, i) * std::f64::consts::PI / 180.0,
                    format!("{obj} per degree of theta_p_max at this pose"),
                ),
                Row::GapBase => (
                    "joint_gap (base)".into(),
                    None,
                    z,
                    format!("{obj} per {u} less joint gap"),
                ),
                Row::GapPlate => (
                    "joint_gap (plate)".into(),
                    None,
                    z,
                    format!("{obj} per {u} less joint gap"),
                ),
                Row::Lower(j) => (
                    format!("{} >= {}", names[j], self.problem.variables[j].min),
                    None,
                    z,
                    format!("{obj} per unit lower bound"),
                ),
                Row::Upper(j) => (
                    format!("{} <= {}", names[j], self.problem.variables[j].max),
                    None,
                    z,
                    format!("{obj} per unit higher bound"),
                ),
                Row::Linear(m) => (
                    self.problem.linear[m].label.clone(),
                    None,
                    z,
                    format!("{obj} per unit of its right-hand side"),
                ),
            };
            out.push(Binding {
                name,
                pose,
                at: pose.and_then(at),
                multiplier,
                unit,
            });
        }
        out.sort_by(|a, b| b.multiplier.total_cmp(&a.multiplier));
        out
    }

    /// Run the convex–concave iteration from the problem's start.
    pub fn run(&self) -> Result<SynthesisResult, SynthesisError> {
        let z0 = self.problem.start_values();
        let start_platform = self.platform(&z0)?;
        let obj = self.problem.objective_index();
        if let Some((k, name, margin)) = self.first_failure(&start_platform) {
            // is any design in the box able to hold the task?
            let relax = self.solve(&self.program(None), 0)?;
            return match relax.status {
                status if status.is_primal_infeasible() => {
                    Err(SynthesisError::Unreachable {
                        message: format!(
                            "even without Lmin (the only non-convex constraint) no values of the variables within their bounds satisfy the leg-length and joint-angle limits at all {} task samples (clarabel: {}); shrink the task region or widen the bounds",
                            self.poses.len(),
                            relax.status
                        ),
                    })
                }
                _ => Err(SynthesisError::BadStart(self.problem.task_error(format!(
                    "the start design ({}) does not hold task sample {} at {}: {name} fails by {:.3e}; the start must hold every sample (choose start values in [variables])",
                    self.problem
                        .variables
                        .iter()
                        .zip(&z0)
                        .map(|(v, x)| format!("{} = {x}", v.var.name()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    k + 1,
                    self.poses[k].describe(),
                    -margin
                )))),
            };
        }
        let mut z = z0.clone();
        let mut history = Vec::new();
        let mut almost = 0;
        let mut converged = false;
        let mut last = None;
        for it in 1..=self.opts.max_iterations {
            let uhat = self.directions(&z);
            let s = self.solve(&self.program(Some(&uhat)), it)?;
            // the convex–concave iterations accept clarabel's reduced
            // accuracy (counted in `almost_solved`, reported)
            match s.status {
                ConeStatus::Solved => {}
                ConeStatus::AlmostSolved => almost += 1,
                other => {
                    return Err(SynthesisError::Subproblem {
                        iteration: it,
                        status: ConeError::Rejected {
                            status: other,
                            iterations: s.iterations,
                            residuals: s.residuals,
                        },
                    })
                }
            }
            let p = self.platform(&s.z)?;
            let v = Self::verify(&p, &self.poses);
            let change = (s.z[obj] - z[obj]).abs();
            let scale = z[obj].abs().max(1.0);
            history.push(SynthesisIteration {
                iteration: it,
                objective: s.z[obj],
                values: s.z.clone(),
                clarabel_status: s.status,
                clarabel_iterations: s.iterations,
                min_relative_margin: v.min_relative_margin,
                feasible: v.passed(),
            });
            z = s.z.clone();
            last = Some(s);
            if change <= self.opts.tolerance * scale {
                converged = true;
                break;
            }
        }
        let s = last.expect("at least one iteration");
        let platform = self.platform(&z)?;
        let binding = self.binding(&s, &platform);
        let spec = &self.problem.variables[obj];
        let lower_binds = binding
            .iter()
            .any(|b| b.name == format!("{} >= {}", spec.var.name(), spec.min));
        if lower_binds && z[obj] <= spec.min + 1e-6 * (spec.max - spec.min) {
            return Err(SynthesisError::Unbounded(self.problem.variable_error(
                obj,
                "min",
                format!(
                    "the optimum sits on this bound ({} = {}): the task region does not limit {} from below, so the bound, not the task, decides the answer; lower it",
                    spec.var.name(),
                    spec.min,
                    spec.var.name()
                ),
            )));
        }
        let task_check = Self::verify(&platform, &self.poses);
        let verify_check = Self::verify(&platform, &self.problem.verify.poses());
        let status = if task_check.interference_failing > 0 {
            SynthesisStatus::Interference
        } else if !task_check.passed() || !verify_check.passed() {
            SynthesisStatus::VerificationFailed
        } else if !converged {
            SynthesisStatus::NotConverged
        } else {
            SynthesisStatus::Solved
        };
        Ok(SynthesisResult {
            status,
            converged,
            minimised: spec.var.name(),
            objective: z[obj],
            start_objective: z0[obj],
            names: self
                .problem
                .variables
                .iter()
                .map(|v| v.var.name())
                .collect(),
            values: z,
            start_values: z0,
            iterations: history.len(),
            all_iterates_feasible: history.iter().all(|h| h.feasible),
            almost_solved: almost,
            history,
            binding,
            task_check,
            verify_check,
            platform,
            start_platform,
        })
    }
}
