//! One local SCP run as a state ([`LocalRun`]): its start, its iteration
//! ([`LocalRun::step`]) and its acceptance; the checks at the design itself
//! and the result are in `finish.rs`.

use super::*;

impl<'a> Scp<'a> {
    /// Start a local run from scaled `s0` (start number `start_index`).
    pub fn start(&self, start_index: usize, s0: &[f64]) -> Result<LocalRun<'_, 'a>, DesignError> {
        let n = self.ev.n();
        let o = self.opts;
        let s = s0.to_vec();
        let Some(rule) = self.rule(&s)? else {
            return Err(self.empty_start(&self.unscale(&s), Some(start_index)));
        };
        let e = self.ev.evaluate(&s, &rule, true)?;
        if e.volume <= 0.0 {
            return Err(self.empty_start(&self.unscale(&s), Some(start_index)));
        }
        Ok(LocalRun {
            scp: self,
            start_index,
            s0: s0.to_vec(),
            s,
            v0: e.volume,
            e,
            rule,
            b: DMatrix::<f64>::identity(n, n),
            radius: o.initial_radius,
            history: Vec::new(),
            almost: 0,
            stop: None,
            last_sub: None,
            iterations: 0,
            eps: o.sampling_radius,
            kink: false,
            bradius: o.sampling_radius,
            certificate: None,
            bundle: Vec::new(),
            checks: 0,
            refinements: 0,
            prox: 1.0,
            resample: true,
            unsampled: 0,
            checked: None,
            dominated_by: None,
            floor: o.min_sampling_radius,
        })
    }

    /// Start a local run from scaled `s0` with the state `warm` of an
    /// earlier run nearby (the sensitivity re-solve, a front's next point):
    /// its metric, trust radii, phase, proximity weight and the panels and
    /// azimuths of its final rule (the rule's centre is found afresh at
    /// `s0`). The sampling radius restarts one level above the earlier
    /// run's, so that a certificate is again earned at `ε_min`.
    pub fn start_warm(
        &self,
        start_index: usize,
        s0: &[f64],
        warm: &WarmStart,
    ) -> Result<LocalRun<'_, 'a>, DesignError> {
        let n = self.ev.n();
        let o = self.opts;
        let mut run = self.start(start_index, s0)?;
        if warm.metric.shape() != (n, n) {
            return Ok(run);
        }
        if warm.panels != run.rule.panels || warm.azimuth != run.rule.azimuth {
            run.rule.panels = warm.panels;
            run.rule.azimuth = warm.azimuth;
            run.e = self.ev.evaluate(&run.s, &run.rule, true)?;
            run.v0 = run.e.volume;
        }
        run.b = warm.metric.clone();
        run.radius = warm.radius.clamp(o.sampling_radius, o.initial_radius);
        run.kink = warm.kink;
        run.eps = (10.0 * warm.eps).min(o.sampling_radius);
        run.bradius = warm.bradius.clamp(run.eps, o.initial_radius);
        run.prox = warm.prox;
        Ok(run)
    }

    /// One local run from scaled start `s0`, to its stop.
    pub fn local(&self, start_index: usize, s0: &[f64]) -> Result<LocalOptimum, DesignError> {
        let mut run = self.start(start_index, s0)?;
        while !run.done() {
            run.step()?;
        }
        run.finish()
    }
}

/// One local SCP run as a state: [`LocalRun::step`] performs one iteration
/// and returns it, [`LocalRun::done`] says whether the run has stopped and
/// [`LocalRun::finish`] gives its result.
///
/// Smooth phase: the trust-region SQP step with the BFGS model. When its
/// trust radius falls below the sampling radius `ε` (the smooth model
/// keeps failing: a kink), the run switches to the nonsmooth phase for
/// good: at each iterate it samples the gradients in the ε-ball
/// (gradient sampling, Burke–Lewis–Overton 2005) and
/// - if the min-norm measure is below its tolerance, shrinks `ε` by 10
///   (down to `ε_min`; at `ε_min` the run stops `nonsmooth_stationary`);
/// - otherwise takes a bundle step: the subproblem with the cutting-plane
///   model `max_j g_jᵀd` of the sampled gradients (the kink's pieces, a
///   variable-metric bundle step in the BFGS metric of the smooth phase,
///   cf. Lukšan & Vlček 1998) in place of `gᵀd`, under the same
///   linearised constraints and SOC trust region, accepted by actual vs
///   predicted merit reduction like the smooth step.
pub struct LocalRun<'s, 'a> {
    scp: &'s Scp<'a>,
    start_index: usize,
    s0: Vec<f64>,
    /// The iterate (scaled).
    s: Vec<f64>,
    /// Its evaluation on `rule`.
    e: Eval,
    rule: FrozenRule,
    /// The objective's scale: the start's fixed-node volume.
    v0: f64,
    /// The BFGS metric.
    b: DMatrix<f64>,
    /// The smooth trust radius.
    radius: f64,
    history: Vec<Iteration>,
    almost: usize,
    stop: Option<StopReason>,
    /// The subproblem of a first-order stop (and its rows).
    last_sub: Option<(Sub, Rows)>,
    iterations: usize,
    /// The sampling radius of the nonsmooth phase.
    eps: f64,
    /// In the nonsmooth phase.
    kink: bool,
    /// The bundle trust radius.
    bradius: f64,
    certificate: Option<Stationarity>,
    bundle: Vec<BundlePoint>,
    /// The checks at the design itself before a converged stop
    /// ([`LocalRun::confirm`]) done so far.
    checks: usize,
    /// The rule was refined (or re-centred) this many times by the checks.
    refinements: usize,
    /// The bundle phase's proximity weight `u` (its model's metric is
    /// `u·B`): halved after a step the model under-predicted by more than
    /// 1.5× that stopped short of the trust region (the smooth phase's BFGS
    /// metric, inflated by gradient jumps across the kink, held it back),
    /// doubled (up to 1) after a poor one (Kiwiel's proximity control).
    prox: f64,
    /// The next bundle iteration samples the ε-ball afresh (see
    /// [`LocalRun::step`]).
    resample: bool,
    /// Bundle iterations since the last sample.
    unsampled: usize,
    /// The adaptive volume of the last check at the design itself.
    checked: Option<VolumeResult>,
    /// The final sampling radius: `ε_min`, or the radius within which the
    /// volume cannot change by more than its tolerance if that is larger
    /// (at most `ε₀/10`; [`LocalRun::resolution`]).
    floor: f64,
    /// The start whose checked volume dominated this one's
    /// ([`LocalRun::prune`]).
    dominated_by: Option<usize>,
}

/// Most checks before a converged stop ([`LocalRun::confirm`]): each
/// refines the frozen rule (twice the panels and azimuths) or re-centres the
/// conditioning sample; the result says whether the last one passed.
const MAX_CHECKS: usize = 5;

/// The outcome of the checks at the result's own design.
struct Check {
    adaptive: VolumeResult,
    /// `|V_frozen − V_adaptive|` (of the objective: the volume or the GCI).
    bias: f64,
    /// Whether the bias is within the adaptive result's stated error (with
    /// a volume floor, the volume's too: `Evaluator::bias`).
    agree: bool,
    /// The largest relative violation with the conditioning sample about the
    /// design's own centre.
    violation: f64,
    /// The margins themselves (empty when the workspace has no centre).
    margins: Vec<f64>,
    fresh: Option<FrozenRule>,
}

impl LocalRun<'_, '_> {
    /// Whether the run has stopped.
    pub fn done(&self) -> bool {
        self.stop.is_some()
    }

    /// The iterations so far.
    pub fn history(&self) -> &[Iteration] {
        &self.history
    }

    /// The start number.
    pub fn start_index(&self) -> usize {
        self.start_index
    }

    /// The adaptive volume of the last check at the design itself (a
    /// first-order stop being confirmed), if any.
    pub fn checked_volume(&self) -> Option<&VolumeResult> {
        self.checked.as_ref()
    }

    /// Stop the run as dominated by start `by` (its checked volume is
    /// clearly larger; see `optimise`).
    pub fn prune(&mut self, by: usize) {
        if self.stop.is_none() {
            self.stop = Some(StopReason::Dominated);
            self.dominated_by = Some(by);
        }
    }

    /// The radius within which a constraint counts as active for the
    /// stationarity test ([`sample`]): the bundle trust radius, at most
    /// `ε₀` (the smooth phase's, before the bundle phase).
    fn active_radius(&self) -> f64 {
        let r = if self.kink { self.bradius } else { self.radius };
        r.min(self.scp.opts.sampling_radius)
    }

    /// The final sampling radius given the gradients of a sample: the
    /// radius `ε_r = tol_V / max_j ‖∇V(y_j)‖/V` within which the volume
    /// changes by less than its relative tolerance `tol_V` (the objective's
    /// own resolution: the orientation box's volume has a kink wherever a
    /// ray's binding orientation switches, so densely that below `ε_r` the
    /// sampled hull resolves kinks smaller than the volume's stated error),
    /// between `ε_min` and `ε₀/10` (at least one shrink of `ε`).
    fn resolution(&self, sample: &[BundlePoint]) -> f64 {
        let o = self.scp.opts;
        let g = sample
            .iter()
            .map(|p| p.g.iter().map(|x| x * x).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
            * self.v0
            / self.e.volume.max(1e-300);
        let r = if g > 0.0 {
            o.volume_tolerance / g
        } else {
            o.min_sampling_radius
        };
        r.min(0.1 * o.sampling_radius).max(o.min_sampling_radius)
    }

    /// The merit `φ = f + ρ Σ max(0, −c_j)`.
    fn merit(&self, e: &Eval) -> f64 {
        -e.volume / self.v0
            + self.scp.opts.penalty * e.cons.iter().map(|c| (-c).max(0.0)).sum::<f64>()
    }

    /// The fixed-node evaluation at accepted `st` (trial `t`), with the rule
    /// renewed only when the workspace's centre has moved by more than 5 %
    /// of Lmax: every renewal changes the fixed-node objective by its
    /// quadrature error, which near the optimum is larger than the gains
    /// left. Returns whether the rule was renewed.
    fn accept(&mut self, st: &[f64], t: Eval) -> Result<(Eval, bool), DesignError> {
        let scp = self.scp;
        let l_max = scp.ev.problem.platform.limits().l_max;
        let renewed = scp
            .rule(st)?
            .filter(|r| (r.centre - self.rule.centre).norm() > 0.05 * l_max);
        Ok(match renewed {
            Some(r) => {
                self.rule = r;
                (scp.ev.evaluate(st, &self.rule, true)?, true)
            }
            None => (t, false),
        })
    }

    fn record(&mut self, it: Iteration) -> Option<Iteration> {
        self.history.push(it);
        Some(it)
    }

    /// One iteration: returns it (`None` when the run stopped without one,
    /// on a first-order test or the iteration limit).
    pub fn step(&mut self) -> Result<Option<Iteration>, DesignError> {
        if self.stop.is_some() {
            return Ok(None);
        }
        let scp = self.scp;
        let o = scp.opts;
        let n = scp.ev.n();
        let k = self.iterations + 1;
        if k > o.max_iterations {
            self.stop = Some(StopReason::MaxIterations);
            return Ok(None);
        }
        self.iterations = k;
        let viol = self.e.violation();
        let mut measure = None;
        let mut step = StepKind::Smooth;
        let sample_now = self.kink && (self.resample || self.bundle.is_empty());
        let pieces = if self.kink && !sample_now {
            // a bundle step on the bundle as it stands (the last good step's
            // point and gradient are in it): the ε-ball is sampled again
            // after a null or poor step, every fourth iteration, and always
            // before a stationarity test
            self.unsampled += 1;
            step = StepKind::Bundle;
            Some(cutting_planes(
                &self.bundle,
                &self.s,
                -self.e.volume / self.v0,
            ))
        } else if self.kink {
            self.unsampled = 0;
            let (st, sample) = scp.sampled(
                &self.s,
                &self.e,
                &self.rule,
                self.v0,
                (self.eps, self.active_radius()),
                scp.sample_seed(self.start_index, k),
                &self.bundle,
                (self.start_index, k),
            )?;
            self.floor = self.resolution(&sample);
            self.bundle.extend(sample);
            measure = Some(st.measure);
            if st.stationary && viol <= 1e-9 {
                // at the final radius (the resolution radius moves with the
                // gradient: a shrink by less than 2× is no new level)
                let mut last = self.eps < 2.0 * self.floor;
                if last && !self.confirm()? {
                    // the objective or the sample changed: sample again
                    last = false;
                    measure = None;
                }
                if !last {
                    self.eps = (0.1 * self.eps).max(self.floor);
                }
                let it = Iteration {
                    iteration: k,
                    volume: self.e.volume,
                    radius: self.bradius,
                    violation: viol,
                    ratio: 0.0,
                    accepted: false,
                    step: if last {
                        StepKind::Certify
                    } else if measure.is_none() {
                        StepKind::Refine
                    } else {
                        StepKind::ShrinkEpsilon
                    },
                    epsilon: self.eps,
                    measure,
                    panels: self.rule.panels,
                    azimuth: self.rule.azimuth,
                };
                if last {
                    self.stop = Some(StopReason::NonsmoothStationary);
                    self.certificate = Some(st);
                }
                return Ok(self.record(it));
            }
            step = StepKind::Bundle;
            Some(cutting_planes(
                &self.bundle,
                &self.s,
                -self.e.volume / self.v0,
            ))
        } else {
            None
        };
        let tr = if self.kink { self.bradius } else { self.radius };
        let model = match &pieces {
            Some(p) => Model::Bundle(p),
            None => Model::Smooth,
        };
        // the bundle model's metric carries the proximity weight
        let metric = if self.kink {
            &self.b * self.prox
        } else {
            self.b.clone()
        };
        let (sub, rows) = scp.subproblem(
            &self.s,
            &self.e,
            self.v0,
            &metric,
            tr,
            model,
            (self.start_index, k),
        )?;
        self.almost += usize::from(sub.almost);
        let e = &self.e;
        let dn = sub.d.iter().map(|x| x * x).sum::<f64>().sqrt();
        let lin_viol: f64 = e
            .cons
            .iter()
            .zip(&e.cons_grad)
            .map(|(c, g)| (-(c + g.iter().zip(&sub.d).map(|(a, b)| a * b).sum::<f64>())).max(0.0))
            .sum();
        let dv = DVector::from_column_slice(&sub.d);
        let linear = if self.kink {
            sub.tau
        } else {
            -e.grad.iter().zip(&sub.d).map(|(g, d)| g * d).sum::<f64>() / self.v0
        };
        let model = linear + 0.5 * (dv.transpose() * &metric * &dv)[(0, 0)];
        let rho = o.penalty;
        let pred = self.merit(e) - (-e.volume / self.v0 + model + rho * lin_viol);
        if !self.kink {
            let first_order = if dn <= o.step_tolerance && viol <= 1e-9 && dn < 0.5 * self.radius {
                Some(StopReason::FirstOrderStep)
            } else if pred <= o.gain_tolerance && viol <= 1e-9 {
                Some(StopReason::FirstOrderGain)
            } else {
                None
            };
            if let Some(stop) = first_order {
                if self.confirm()? {
                    self.stop = Some(stop);
                    self.last_sub = Some((sub, rows));
                    return Ok(None);
                }
                let it = self.refine_iteration(k);
                return Ok(self.record(it));
            }
        }
        let st: Vec<f64> = self
            .s
            .iter()
            .zip(&sub.d)
            .map(|(a, b)| (a + b).clamp(0.0, 1.0))
            .collect();
        // a bundle model without predicted gain is a failed step (the
        // sample says no descent within the radius: shrink it)
        let trial = if pred <= 0.0 {
            None
        } else {
            match scp.design(&st).platform() {
                Ok(_) => Some(scp.ev.evaluate(&st, &self.rule, true)?),
                Err(_) => None,
            }
        };
        let (ratio, accepted) = match &trial {
            Some(t) => {
                let ared = self.merit(&self.e) - self.merit(t);
                let r = if pred > 0.0 { ared / pred } else { -1.0 };
                (r, r >= 0.1)
            }
            None => (-1.0, false),
        };
        if accepted {
            let t = trial.expect("accepted trials exist");
            if !self.kink {
                self.update_bfgs(&st, &t, n);
            }
            let r = if self.kink {
                &mut self.bradius
            } else {
                &mut self.radius
            };
            let short = dn <= 0.9 * *r;
            if ratio > 0.75 && !short {
                *r = (2.0 * *r).min(1.0);
            } else if ratio < 0.25 {
                *r *= 0.5;
            }
            if self.kink {
                if ratio > 1.5 && short {
                    self.prox = (0.5 * self.prox).max(1e-3);
                } else if ratio < 0.25 {
                    self.prox = (2.0 * self.prox).min(1.0);
                }
                self.resample = ratio < 0.5 || self.unsampled >= 3;
                self.bundle.push(BundlePoint {
                    y: st.clone(),
                    f: -t.volume / self.v0,
                    g: t.grad.iter().map(|g| -g / self.v0).collect(),
                });
            }
            let (ev, renewed) = self.accept(&st, t)?;
            self.e = ev;
            self.s = st;
            if renewed {
                // another objective: the bundle's values no longer apply
                self.bundle.clear();
                self.resample = true;
            }
            prune(&mut self.bundle, &self.s);
        } else if self.kink {
            self.resample = true;
            // a null step: the trial's gradient (the piece the model
            // missed) joins the bundle
            if let Some(t) = &trial {
                self.bundle.push(BundlePoint {
                    y: st.clone(),
                    f: -t.volume / self.v0,
                    g: t.grad.iter().map(|g| -g / self.v0).collect(),
                });
            }
            // Halve toward the failed step, unless the model predicted no
            // gain at all (a step of nearly zero length from a subproblem
            // that found no descent within the radius): then the step's
            // length says nothing about the model's validity, and cutting
            // the radius to it would collapse the region in one null step
            // (seen on the plain max_volume: 0.05 → 8e-9); halve instead
            // and sample afresh.
            self.bradius = if pred > 0.0 {
                0.5 * dn.min(self.bradius)
            } else {
                0.5 * self.bradius
            };
        } else {
            self.radius = 0.25 * dn.min(self.radius);
        }
        if !self.kink && self.radius < self.eps {
            // the smooth model keeps failing: a kink
            self.kink = true;
            self.bradius = self.eps;
            self.resample = true;
        }
        let it = Iteration {
            iteration: k,
            volume: self.e.volume,
            radius: if self.kink && step == StepKind::Bundle {
                self.bradius
            } else {
                self.radius
            },
            violation: self.e.violation(),
            ratio,
            accepted,
            step,
            epsilon: self.eps,
            measure,
            panels: self.rule.panels,
            azimuth: self.rule.azimuth,
        };
        if (self.kink && self.bradius < o.min_radius) || self.radius < o.min_radius {
            self.stop = Some(StopReason::TrustRegionCollapsed);
        }
        Ok(self.record(it))
    }

    /// The iteration that re-centred or refined the rule.
    fn refine_iteration(&self, k: usize) -> Iteration {
        Iteration {
            iteration: k,
            volume: self.e.volume,
            radius: if self.kink { self.bradius } else { self.radius },
            violation: self.e.violation(),
            ratio: 0.0,
            accepted: false,
            step: StepKind::Refine,
            epsilon: self.eps,
            measure: None,
            panels: self.rule.panels,
            azimuth: self.rule.azimuth,
        }
    }

    /// Damped BFGS on `f = −V/V₀` (Powell) after the step to `st` with
    /// trial evaluation `t`: keeps `B` positive definite; the bundle phase
    /// keeps the smooth phase's metric (gradient differences across a kink
    /// are no curvature).
    fn update_bfgs(&mut self, st: &[f64], t: &Eval, n: usize) {
        let v0 = self.v0;
        let sv = DVector::from_iterator(n, st.iter().zip(&self.s).map(|(a, b)| a - b));
        let yv = DVector::from_iterator(
            n,
            t.grad.iter().zip(&self.e.grad).map(|(a, b)| -(a - b) / v0),
        );
        let b = &self.b;
        let bs = b * &sv;
        let sbs = sv.dot(&bs);
        let sy = sv.dot(&yv);
        if sbs > 1e-300 {
            let theta = if sy >= 0.2 * sbs {
                1.0
            } else {
                0.8 * sbs / (sbs - sy)
            };
            let r = &yv * theta + &bs * (1.0 - theta);
            let sr = sv.dot(&r);
            if sr > 1e-300 {
                self.b = b - (&bs * bs.transpose()) / sbs + (&r * r.transpose()) / sr;
            }
        }
    }
}

mod finish;
