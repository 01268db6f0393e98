//! The end of a local run: the checks at the design itself before a
//! converged stop, and the result.

use super::*;

impl LocalRun<'_, '_> {
    /// The checks at the design itself: its adaptive volume at the
    /// problem's tolerance against the frozen-rule volume the run optimises,
    /// and the nonlinear constraints with the conditioning sample renewed
    /// about the design's own centre.
    fn check(&self) -> Result<Check, DesignError> {
        let scp = self.scp;
        let platform = scp.design(&self.s).platform().map_err(FileError::from)?;
        let vo = scp.ev.problem.volume_options(scp.opts.volume_tolerance);
        let adaptive = volume(&platform, &scp.ev.problem.objective, &vo)?;
        let fresh = scp.ev.rule(&self.s, self.rule.panels, self.rule.azimuth)?;
        let margins = match &fresh {
            Some(r) => scp.ev.margins(&self.s, r, &adaptive),
            None => self.e.cons.clone(),
        };
        let violation = margins.iter().map(|c| (-c).max(0.0)).fold(0.0, f64::max);
        let (bias, agree) = scp.ev.bias(&self.e, &adaptive);
        Ok(Check {
            bias,
            agree,
            adaptive,
            violation,
            margins,
            fresh,
        })
    }

    /// Before a converged stop: the stop stands (`true`) when the frozen
    /// rule's volume agrees with the adaptive volume within the latter's
    /// stated error and every constraint holds with the conditioning sample
    /// about the design's own centre. Otherwise the rule is re-centred
    /// there, refined (twice the panels and azimuths) when the volumes
    /// disagree, the iterate re-evaluated on it and the run goes on (at most
    /// [`MAX_CHECKS`] times; the result then states the disagreement).
    pub(super) fn confirm(&mut self) -> Result<bool, DesignError> {
        if self.checks >= MAX_CHECKS {
            return Ok(true);
        }
        self.checks += 1;
        let c = self.check()?;
        self.checked = Some(c.adaptive.clone());
        let agree = c.agree;
        if agree && c.violation <= 1e-9 {
            return Ok(true);
        }
        let Some(mut rule) = c.fresh else {
            return Ok(true);
        };
        if !agree {
            rule.panels = (2 * self.rule.panels).min(64);
            rule.azimuth = (2 * self.rule.azimuth).min(MAX_AZIMUTH);
            if rule.panels == self.rule.panels
                && rule.azimuth == self.rule.azimuth
                && c.violation <= 1e-9
            {
                return Ok(true);
            }
        }
        self.rule = rule;
        self.e = self.scp.ev.evaluate(&self.s, &self.rule, true)?;
        // another objective: the bundle's values no longer apply
        self.bundle.clear();
        self.resample = true;
        self.refinements += 1;
        Ok(false)
    }

    /// The result of the run (stopped or not: an unfinished run reports
    /// `max_iterations`): the multipliers of the last subproblem and the
    /// nonsmooth measure at `ε_min` unless the stop certified it.
    pub fn finish(mut self) -> Result<LocalOptimum, DesignError> {
        let scp = self.scp;
        let o = scp.opts;
        let stop = self.stop.unwrap_or(StopReason::MaxIterations);
        let (sub, rows) = match self.last_sub.take() {
            Some(s) => s,
            None => {
                let (sub, rows) = scp.subproblem(
                    &self.s,
                    &self.e,
                    self.v0,
                    &self.b,
                    self.radius.max(o.min_radius),
                    Model::Smooth,
                    (self.start_index, self.iterations + 1),
                )?;
                self.almost += usize::from(sub.almost);
                (sub, rows)
            }
        };
        let lin = rows.linearisation(&self.e, self.v0);
        let (mut active, kkt) =
            subproblem::multipliers(&lin, &sub, scp.ev.problem, &scp.ev.scaling);
        let stationarity = match self.certificate.take() {
            Some(c) => c,
            None => {
                scp.sampled(
                    &self.s,
                    &self.e,
                    &self.rule,
                    self.v0,
                    (self.floor, self.active_radius()),
                    scp.sample_seed(self.start_index, self.iterations + 1),
                    &self.bundle,
                    (self.start_index, self.iterations + 1),
                )?
                .0
            }
        };
        if stop == StopReason::NonsmoothStationary {
            // the smooth subproblem's multipliers do not apply at a kink:
            // report the cone multipliers of the certificate
            active = stationarity.active.clone();
        }
        // the result's own numbers: its adaptive volume and the constraints
        // with the conditioning sample about its own centre
        let check = self.check()?;
        let violation = self.e.violation().max(check.violation);
        Ok(LocalOptimum {
            start_index: self.start_index,
            start: scp.unscale(&self.s0),
            x: scp.unscale(&self.s),
            start_volume: self.v0,
            volume: self.e.volume,
            stop,
            iterations: self.iterations,
            violation,
            margins: scp
                .ev
                .ids
                .iter()
                .zip(&check.margins)
                .map(|(id, m)| Margin {
                    id: *id,
                    name: id.name(),
                    margin: *m,
                })
                .collect(),
            final_volume: check.adaptive,
            objective_error: check.bias,
            rule_panels: self.rule.panels,
            rule_azimuth: self.rule.azimuth,
            refinements: self.refinements,
            active,
            kkt,
            stationarity,
            almost_solved: self.almost,
            dominated_by: self.dominated_by,
            warm: Some(WarmStart {
                metric: self.b.clone(),
                radius: self.radius,
                kink: self.kink,
                eps: self.eps,
                bradius: self.bradius,
                prox: self.prox,
                panels: self.rule.panels,
                azimuth: self.rule.azimuth,
            }),
            history: self.history,
        })
    }
}
