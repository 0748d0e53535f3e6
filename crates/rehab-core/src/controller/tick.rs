//! `Controller::tick`: one period of the controller (see the module doc).

use super::blend::{self, CopBlend};
use super::{
    flags, Commands, ControllerError, ControllerParams, DoubleSupportCop, Mode, Sensors, Telemetry,
};
use crate::admittance::{AdmittanceInput, DcmAdmittance};
use crate::gait::cycle::mirrored;
use crate::gait::{LipCycle, Phase, PhaseKind, Stance, WalkSchedule};
use crate::kinematics::{mirror_leg, Side, LEG_JOINTS};
use crate::lip::LipState;
use crate::path::Path;
use crate::planner::{self, Planner, StepPlan};
use crate::polygon::SupportPolygon;
use crate::reference::{self, Reference, Strategy};

/// Most samples of the nominal swing trajectory. The path is a C1 cubic
/// Hermite interpolant: 100 Hz samples (about 100 per single support) are
/// plenty, and keep the controller small enough for a thread's stack.
pub const MAX_SWING_SAMPLES: usize = 512;

/// Largest residual of a single-support plan (m) that is followed: the
/// planner's best effort (its solver out of budget, `Method::BestEffort`)
/// can miss its own initial state by centimetres, and following it would
/// make the reference jump. Such a plan is handled as an infeasible one.
pub const MAX_PLAN_RESIDUAL_M: f64 = 1e-4;

/// The controller: built once, then `tick` at `dt_s`.
#[derive(Clone, Debug)]
pub struct Controller {
    params: ControllerParams,
    cycle: LipCycle,
    schedule: WalkSchedule,
    /// Swing path of the left leg (the right leg's is its mirror).
    path: Path<MAX_SWING_SAMPLES>,
    planner: Planner,
    admittance: DcmAdmittance,
    /// Index of the current phase; `len` once the walk is over.
    phase: usize,
    phase_time: f64,
    /// Nominal time reached in the single support (s).
    tau: f64,
    /// Reference state for the next tick, planning frame of the phase.
    next_reference: LipState,
    /// The double support's plan (made once at its start), or the last
    /// feasible single-support plan with the time elapsed since it.
    phase_plan: Option<(StepPlan, f64)>,
    /// Nominal plan of the first single support when it starts from the
    /// schedule's launch state rather than the cycle's start (planning
    /// frame of that phase); the other single supports follow the cycle's.
    launch_plan: Option<StepPlan>,
    /// The double support's continuous-CoP perturbation
    /// ([`DoubleSupportCop::Continuous`]), made with its plan.
    blend: Option<CopBlend>,
    /// Rate of the previous tick, and the mean rate of the last single support.
    rate: f64,
    previous_step_rate: f64,
    time: f64,
    telemetry: Telemetry,
    /// The swing sole has landed before the end of its path
    /// ([`Controller::touch_down`]): the rest of the single support runs
    /// with the leg released.
    swing_landed: bool,
}

fn leg(q: &[f64; 12], side: Side) -> [f64; LEG_JOINTS] {
    let o = side.index() * LEG_JOINTS;
    core::array::from_fn(|j| q.get(o + j).copied().unwrap_or(0.0))
}

fn all_finite(s: &Sensors) -> bool {
    s.q.iter()
        .chain(&s.q_dot)
        .chain(&s.com)
        .chain(&s.com_velocity)
        .all(|v| v.is_finite())
}

fn grow(p: &SupportPolygon, m: f64) -> SupportPolygon {
    SupportPolygon::new([p.min[0] - m, p.min[1] - m], [p.max[0] + m, p.max[1] + m])
}

impl Controller {
    /// A controller for `steps` steps of `cycle` from and to standing in
    /// `params.stance`, with the nominal swing trajectory of the left leg
    /// sampled every `swing_dt_s` seconds over the single support.
    pub fn new(
        cycle: &LipCycle,
        steps: usize,
        swing: &[[f64; LEG_JOINTS]],
        swing_dt_s: f64,
        params: ControllerParams,
    ) -> Result<Self, ControllerError> {
        params.validate()?;
        let path = Path::from_slice(swing, swing_dt_s).map_err(ControllerError::Path)?;
        let ss = cycle.params.single_support_s;
        if (path.duration() - ss).abs() > 0.5 * swing_dt_s.max(params.dt_s) {
            return Err(ControllerError::SwingDuration {
                swing_s: path.duration(),
                single_support_s: ss,
            });
        }
        let schedule = match params.stance {
            Stance::SideBySide => WalkSchedule::new(cycle, steps),
            Stance::Staggered => WalkSchedule::staggered(cycle, steps),
        }
        .map_err(ControllerError::Schedule)?;
        let admittance =
            DcmAdmittance::new(params.admittance).map_err(ControllerError::Admittance)?;
        let first = schedule
            .phases()
            .first()
            .map(|p| p.initial)
            .unwrap_or_default();
        let launch_plan = schedule
            .phases()
            .iter()
            .find(|p| p.kind == PhaseKind::Single)
            .filter(|p| {
                let start = if p.support == Side::Left {
                    cycle.single_start
                } else {
                    mirrored(&cycle.single_start)
                };
                p.initial != start
            })
            .and_then(|p| planner::plan(&p.problem(p.initial, cycle.omega, ss, [ss, ss])).ok());
        Ok(Self {
            params,
            cycle: *cycle,
            schedule,
            path,
            planner: Planner::new(),
            admittance,
            phase: 0,
            phase_time: 0.0,
            tau: 0.0,
            next_reference: first,
            phase_plan: None,
            launch_plan,
            blend: None,
            rate: 1.0,
            previous_step_rate: 1.0,
            time: 0.0,
            telemetry: Telemetry::default(),
            swing_landed: false,
        })
    }

    /// The schedule of the walk.
    pub fn schedule(&self) -> &WalkSchedule {
        &self.schedule
    }

    /// The nominal cycle.
    pub fn cycle(&self) -> &LipCycle {
        &self.cycle
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// The swing path (left leg).
    pub fn path(&self) -> &Path<MAX_SWING_SAMPLES> {
        &self.path
    }

    /// The current double support's continuous-CoP blend, if any.
    pub fn blend(&self) -> Option<&CopBlend> {
        self.blend.as_ref()
    }

    /// The record of the last tick.
    pub fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }

    /// The current phase, `None` once the walk is over.
    pub fn current_phase(&self) -> Option<&Phase> {
        self.schedule.phases().get(self.phase)
    }

    /// Whether the walk is over.
    pub fn is_done(&self) -> bool {
        self.current_phase().is_none()
    }

    /// Switches strategy (takes effect at the next tick).
    pub fn set_strategy(&mut self, strategy: Strategy) {
        self.params.strategy = strategy;
    }

    /// The swing sole has touched the ground before the end of its path (a
    /// touchdown measured, not scheduled). From the next tick to the end of
    /// the single support, the swing leg is released: no Virtual Guide
    /// torque, [`Commands::swing`] is `None` (a whole-body stack then
    /// holds both soles), and the rate is held (Eq. 5 cannot read a leg
    /// that stands on the ground) unless injected. The LIP reference runs
    /// its single support to the end as planned (OP or TR), so it never
    /// jumps, and the double support starts from it as usual. The ticks
    /// carry [`flags::EARLY_TOUCHDOWN`]. Returns whether a swinging leg was
    /// released (false in any other phase, or if already released).
    pub fn touch_down(&mut self) -> bool {
        let swinging = self
            .current_phase()
            .is_some_and(|p| p.kind == PhaseKind::Single);
        if !swinging || self.swing_landed {
            return false;
        }
        self.swing_landed = true;
        true
    }

    /// One tick: reads `sensors`, writes `out`, records the telemetry.
    pub fn tick(&mut self, sensors: &Sensors, out: &mut Commands) {
        let dt = self.params.dt_s;
        let mut t = Telemetry {
            time_s: self.time,
            ..Telemetry::default()
        };
        let sensors_ok = all_finite(sensors);
        if !sensors_ok {
            t.flags |= flags::SENSOR_FAULT;
        }
        if self.swing_landed {
            t.flags |= flags::EARLY_TOUCHDOWN;
        }
        out.torque = [0.0; 12];
        out.swing = None;
        out.mode = if sensors_ok { Mode::Run } else { Mode::Hold };
        let Some(phase) = self.current_phase().copied() else {
            // The walk is over: stand at rest over the last stance, with the
            // DCM admittance (Eq. 7) still closing the loop about the rest
            // state. A fixed `u_d` at the centre leaves the CoM unobserved:
            // on the rapier robot the nominal walk then fell forwards 1.1 s
            // after its final transfer ended. Bad sensors: hold, `u_d` on
            // the rest point.
            out.mode = if sensors_ok { Mode::Stand } else { Mode::Hold };
            if let Some(last) = self.schedule.phases().last().copied() {
                let rest = Reference {
                    state: last.terminal,
                    cop: last.terminal.com(),
                };
                self.support_leg(&last, &rest, sensors, sensors_ok, out, &mut t);
            } else {
                out.desired_cop = [0.0; 2];
                t.desired_cop = [0.0; 2];
            }
            self.telemetry = t;
            self.time += dt;
            return;
        };
        t.phase = Some(phase.kind);
        t.step = phase.step;
        t.support = phase.support;
        t.phase_time_s = self.phase_time;
        let finished;
        let reference = match phase.kind {
            PhaseKind::Single => {
                let (r, done) = self.single_support(&phase, sensors, sensors_ok, out, &mut t);
                finished = done;
                r
            }
            _ => {
                let (r, done) = self.double_support(&phase, &mut t);
                finished = done;
                r
            }
        };
        self.support_leg(&phase, &reference, sensors, sensors_ok, out, &mut t);
        self.telemetry = t;
        self.time += dt;
        if finished {
            self.next_phase();
        }
    }

    /// Single support: the swing leg and the reference of the support leg.
    fn single_support(
        &mut self,
        phase: &Phase,
        s: &Sensors,
        sensors_ok: bool,
        out: &mut Commands,
        t: &mut Telemetry,
    ) -> (Reference, bool) {
        let dt = self.params.dt_s;
        let nominal = self.cycle.params.single_support_s;
        let swing = phase.support.other();
        let mirror = swing == Side::Right;
        let oriented = |q: [f64; LEG_JOINTS]| if mirror { mirror_leg(&q) } else { q };
        let (q, q_dot) = (oriented(leg(&s.q, swing)), oriented(leg(&s.q_dot, swing)));
        let tau = self.tau.min(nominal);
        // The set point is held over a tick while the leg moves along it: at
        // the end of the tick the leg is on average half a tick ahead of it.
        // Eq. (5) compares the leg with the set point advanced by half a tick;
        // without this it reads the velocity high by Kp dt / (2 Kd), 6 % with
        // the device gains.
        let held = (tau + 0.5 * self.rate * dt).min(nominal);
        let here = self.path.evaluate(self.path.sigma_at(held));
        let speed = norm(&self.path.nominal_velocity(tau)).max(1e-9);
        // The patient's rate: injected, or Eq. (5) divided by the nominal path speed.
        let raw_rate = if !sensors_ok {
            t.target_velocity = self.rate * speed;
            self.rate
        } else if s.injected_rate.is_finite() {
            t.target_velocity = s.injected_rate * speed;
            s.injected_rate
        } else if self.swing_landed {
            t.target_velocity = self.rate * speed;
            self.rate
        } else {
            match self
                .params
                .guide
                .raw_target_velocity(&here.point, &here.tangent, &q, &q_dot)
            {
                Ok(v) => {
                    t.target_velocity = v;
                    let f = self.params.reading_filter_s;
                    if f > 0.0 {
                        self.rate + dt / (f + dt) * (v / speed - self.rate)
                    } else {
                        v / speed
                    }
                }
                Err(_) => {
                    t.flags |= flags::GUIDE_FAULT;
                    t.target_velocity = self.rate * speed;
                    self.rate
                }
            }
        };
        let [lo, hi] = self.params.rate_bounds;
        let target_rate = raw_rate.max(lo).min(hi);
        if target_rate != raw_rate {
            t.flags |= flags::TARGET_SATURATED;
        }
        t.target_rate = target_rate;
        let remaining = (nominal - tau).max(0.0);
        let (reference, rate, finished) = match self.params.strategy {
            Strategy::TimeRescaling => {
                let r = self.rescaled_nominal(phase, tau, target_rate);
                t.duration_s = reference::target_duration(remaining, target_rate);
                t.target_duration_s = t.duration_s;
                (r, target_rate, remaining <= target_rate * dt * 0.5)
            }
            Strategy::OnlinePlanning => self.online_planning(phase, remaining, target_rate, t),
        };
        self.rate = rate;
        t.planned_rate = rate;
        t.planned_velocity = rate * speed;
        t.tau_s = tau;
        t.path_length = self.path.length();
        // Advance the schedule sigma* and drive the swing leg along P(sigma*), Eq. (3).
        self.tau = (tau + rate * dt).min(nominal);
        let sigma = self.path.sigma_at(self.tau);
        t.sigma = sigma;
        let at = self.path.evaluate(sigma);
        let sigma_dot = rate * norm(&self.path.nominal_velocity(self.tau));
        if sensors_ok && !self.swing_landed {
            if let Ok(torque) =
                self.params
                    .guide
                    .torque(&at.point, &at.tangent, sigma_dot, &q, &q_dot)
            {
                let torque = oriented(torque);
                let o = swing.index() * LEG_JOINTS;
                for (j, v) in torque.iter().enumerate() {
                    if let Some(slot) = out.torque.get_mut(o + j) {
                        *slot = *v;
                    }
                }
            } else {
                t.flags |= flags::GUIDE_FAULT;
            }
        }
        out.swing = (!self.swing_landed).then_some(swing);
        self.phase_time += dt;
        (reference, finished || self.tau >= nominal)
    }

    /// OP: Problem 1 from the previous reference state, with its fallback.
    fn online_planning(
        &mut self,
        phase: &Phase,
        remaining: f64,
        target_rate: f64,
        t: &mut Telemetry,
    ) -> (Reference, f64, bool) {
        let dt = self.params.dt_s;
        let target = reference::target_duration(remaining, target_rate);
        t.target_duration_s = target;
        let mut problem = phase.problem(
            self.next_reference,
            self.cycle.omega,
            target.min(planner::LIMIT),
            [0.0, f64::INFINITY],
        );
        let (all, lateral) = (
            self.params.replan_margin_m,
            self.params.replan_lateral_margin_m,
        );
        if all > 0.0 || lateral > 0.0 {
            if let Some(p) = problem.polygon.shrunk_xy(all, all + lateral) {
                problem.polygon = p;
            }
        }
        // A plan that misses its own initial state (the solver's best effort)
        // would make the reference jump: it is a failure like any other.
        let plan = self
            .planner
            .plan(&problem, dt)
            .ok()
            .filter(|p| p.residual() <= MAX_PLAN_RESIDUAL_M);
        match plan {
            Some(plan) => {
                let duration = plan.duration();
                let (vlo, vhi) = plan.velocity_bounds(remaining);
                t.rate_bounds = [vlo, vhi];
                t.duration_s = duration;
                if !plan.grants_target() {
                    t.flags |= flags::TARGET_OVERRIDDEN;
                }
                let rate = reference::planned_rate(remaining, duration);
                self.next_reference = plan.state(dt);
                self.phase_plan = Some((plan, dt));
                (reference::planned(&plan), rate, duration <= 0.5 * dt)
            }
            None => {
                t.flags |= flags::PLANNER_FALLBACK;
                match self.phase_plan {
                    Some((plan, elapsed)) if elapsed < plan.duration() => {
                        let left = plan.duration() - elapsed;
                        t.duration_s = left;
                        let r = Reference {
                            state: plan.state(elapsed),
                            cop: plan.cop(elapsed),
                        };
                        self.next_reference = plan.state(elapsed + dt);
                        self.phase_plan = Some((plan, elapsed + dt));
                        (
                            r,
                            reference::planned_rate(remaining, left),
                            left <= 0.5 * dt,
                        )
                    }
                    _ => {
                        let tau = self.cycle.params.single_support_s - remaining;
                        let mut r = self.rescaled_nominal(phase, tau, target_rate);
                        r.cop = phase.polygon.clamp(r.cop);
                        let next_tau = tau + target_rate * dt;
                        self.next_reference =
                            self.rescaled_nominal(phase, next_tau, target_rate).state;
                        t.duration_s = reference::target_duration(remaining, target_rate);
                        (r, target_rate, remaining <= target_rate * dt * 0.5)
                    }
                }
            }
        }
    }

    /// Double support: the reference planned once at the start of the phase.
    fn double_support(&mut self, phase: &Phase, t: &mut Telemetry) -> (Reference, bool) {
        let dt = self.params.dt_s;
        if self.phase_plan.is_none() {
            let rate = if phase.kind == PhaseKind::Double {
                self.previous_step_rate
            } else {
                1.0
            };
            let [lo, hi] = self.params.double_support_bounds;
            let nominal = phase.duration;
            let target = reference::target_duration(nominal, rate)
                .min(hi * nominal)
                .max(lo * nominal);
            let problem = phase.problem(
                self.next_reference,
                self.cycle.omega,
                target,
                [lo * nominal, hi * nominal],
            );
            let plan = match planner::plan(&problem) {
                Ok(p) => Some(p),
                Err(_) => {
                    t.flags |= flags::DOUBLE_SUPPORT_FALLBACK;
                    planner::plan(&phase.problem(
                        phase.initial,
                        self.cycle.omega,
                        nominal,
                        [nominal, nominal],
                    ))
                    .ok()
                }
            };
            self.phase_plan = plan.map(|p| (p, 0.0));
            self.blend = match (plan, self.params.double_support_cop) {
                (Some(p), DoubleSupportCop::Continuous) => self.blend_for(phase, &p),
                _ => None,
            };
            t.target_duration_s = target;
        }
        let Some((plan, elapsed)) = self.phase_plan else {
            // Not even the nominal phase plans: hold the nominal end state.
            t.flags |= flags::DOUBLE_SUPPORT_FALLBACK;
            self.next_reference = phase.terminal;
            self.phase_time += dt;
            return (
                Reference {
                    state: phase.terminal,
                    cop: phase.polygon.clamp(phase.terminal.com()),
                },
                self.phase_time >= phase.duration,
            );
        };
        let mut r = Reference {
            state: plan.state(elapsed),
            cop: plan.cop(elapsed),
        };
        let mut next = plan.state(elapsed + dt);
        if let Some(b) = self.blend.as_mut() {
            let d = b.cop(elapsed);
            r.state = blend::add(&r.state, &b.state());
            r.cop = [r.cop[0] + d[0], r.cop[1] + d[1]];
            next = blend::add(&next, &b.advance(elapsed, dt, self.cycle.omega));
        }
        t.duration_s = (plan.duration() - elapsed).max(0.0);
        t.planned_rate = if plan.duration() > 0.0 {
            phase.duration / plan.duration()
        } else {
            0.0
        };
        self.phase_plan = Some((plan, elapsed + dt));
        self.next_reference = next;
        self.phase_time += dt;
        (r, elapsed + dt >= plan.duration() - 0.5 * dt)
    }

    /// The support leg: Eq. (7) around the reference, and the telemetry of it.
    fn support_leg(
        &mut self,
        phase: &Phase,
        r: &Reference,
        s: &Sensors,
        sensors_ok: bool,
        out: &mut Commands,
        t: &mut Telemetry,
    ) {
        let w = self.cycle.omega;
        let margin = self.cycle.params.cop_margin_m;
        // The admittance may use the whole foot; the references keep the margin.
        let polygon = match self.blend {
            // The blended CoP crosses from foot to foot, outside the
            // double support's rectangle: the admittance may follow it.
            Some(_) if phase.kind != PhaseKind::Single => grow(
                &SupportPolygon::new(
                    [
                        phase.polygon.min[0].min(r.cop[0]),
                        phase.polygon.min[1].min(r.cop[1]),
                    ],
                    [
                        phase.polygon.max[0].max(r.cop[0]),
                        phase.polygon.max[1].max(r.cop[1]),
                    ],
                ),
                margin,
            ),
            _ => grow(&phase.polygon, margin),
        };
        let local = |p: [f64; 2]| phase.to_local(p);
        let com = local(s.com);
        let xi = [
            com[0] + s.com_velocity[0] / w,
            com[1] + s.com_velocity[1] / w,
        ];
        let cop_local = if s.cop[0].is_finite() && s.cop[1].is_finite() {
            local(s.cop)
        } else {
            r.cop
        };
        let xi_rate = [w * (xi[0] - cop_local[0]), w * (xi[1] - cop_local[1])];
        let input = AdmittanceInput {
            reference_dcm: r.dcm(w),
            reference_dcm_rate: r.dcm_rate(w),
            reference_cop: r.cop,
            dcm: xi,
            dcm_rate: xi_rate,
            omega: w,
            support_polygon: polygon,
        };
        let desired = if sensors_ok {
            let o = self.admittance.update(&input, self.params.dt_s);
            if o.fault.is_some() {
                t.flags |= flags::ADMITTANCE_FAULT;
            }
            if o.is_saturated() {
                t.flags |= flags::COP_SATURATED;
            }
            o.desired_cop
        } else {
            polygon.clamp(r.cop)
        };
        out.desired_cop = phase.to_world(desired);
        let x = r.state.to_array();
        let pos = phase.to_world([x[0], x[1]]);
        t.reference_state = [pos[0], pos[1], x[2], x[3]];
        t.reference_cop = phase.to_world(r.cop);
        t.reference_cop_excess_m = phase.polygon.excess(r.cop);
        t.desired_cop = out.desired_cop;
        t.dcm = phase.to_world(xi);
        t.reference_dcm = phase.to_world(r.dcm(w));
    }

    /// Moves to the next phase, carrying the reference state across frames.
    fn next_phase(&mut self) {
        let (Some(from), next) = (
            self.current_phase().copied(),
            self.schedule.phases().get(self.phase + 1).copied(),
        ) else {
            return;
        };
        if from.kind == PhaseKind::Single {
            let ss = self.cycle.params.single_support_s;
            self.previous_step_rate = if self.phase_time > 0.0 {
                ss / self.phase_time
            } else {
                1.0
            };
        }
        // The reference at the end of the phase, in the world.
        let end = match (from.kind, self.params.strategy) {
            (PhaseKind::Single, Strategy::TimeRescaling) => from.terminal,
            _ => self.next_reference,
        };
        let x = end.to_array();
        let world = from.to_world([x[0], x[1]]);
        self.phase += 1;
        self.phase_time = 0.0;
        self.tau = 0.0;
        self.phase_plan = None;
        self.blend = None;
        self.swing_landed = false;
        self.planner.reset();
        self.admittance.reset();
        if let Some(n) = next {
            let l = n.to_local(world);
            self.next_reference = LipState::from_array([l[0], l[1], x[2], x[3]]);
        }
    }
}

impl Controller {
    /// The blend of a double support planned as `plan` (planning frame of
    /// `phase`): from the last tick's CoP (at rest: under the CoM) to the
    /// next single support's first nominal CoP (at the end of the walk:
    /// under the CoM at rest).
    fn blend_for(&self, phase: &Phase, plan: &StepPlan) -> Option<CopBlend> {
        let w = self.cycle.omega;
        let start = self
            .telemetry
            .phase
            .map(|_| self.telemetry.reference_cop)
            .map_or(plan.state(0.0).com(), |c| phase.to_local(c));
        let next = self.schedule.phases().get(self.phase + 1);
        let end = match next.filter(|n| n.kind == PhaseKind::Single) {
            // The nominal plan the single support starts from (the launch
            // plan on the first step), already made: no planning here.
            Some(n) => phase.to_local(n.to_world(self.rescaled_nominal(n, 0.0, 1.0).cop)),
            None => phase.terminal.com(),
        };
        let (u0, u1) = (plan.cop(0.0), plan.cop(plan.duration()));
        CopBlend::new(
            [start[0] - u0[0], start[1] - u0[1]],
            [end[0] - u1[0], end[1] - u1[1]],
            plan.duration(),
            (self.params.blend_window_fraction * plan.duration())
                .max(self.cycle.params.double_support_s)
                - self.params.blend_lead_s,
            self.params.blend_lead_s,
            w,
        )
    }

    /// The time-rescaled nominal reference of a single support at nominal
    /// time `tau` (s), planning frame of `phase`: the launch plan on the
    /// first step when there is one, else the cycle's plan (mirrored for a
    /// right support).
    fn rescaled_nominal(&self, phase: &Phase, tau: f64, rate: f64) -> Reference {
        match self.launch_plan.as_ref().filter(|_| phase.step == 1) {
            Some(plan) => reference::time_rescaled(plan, tau, rate),
            None => {
                let r = reference::time_rescaled(&self.cycle.single_plan, tau, rate);
                if phase.support == Side::Left {
                    r
                } else {
                    mirror_reference(&r)
                }
            }
        }
    }
}

fn mirror_reference(r: &Reference) -> Reference {
    Reference {
        state: mirrored(&r.state),
        cop: [r.cop[0], -r.cop[1]],
    }
}

fn norm(v: &[f64; LEG_JOINTS]) -> f64 {
    libm::sqrt(v.iter().map(|x| x * x).sum::<f64>())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::gait::{periodic_cycle, GaitParams};

    /// Samples every 10 ms over `0.95` s of a swing of the left leg (rad):
    /// the hip flexing forward, the knee bending at mid-swing.
    fn swing() -> [[f64; LEG_JOINTS]; 96] {
        core::array::from_fn(|k| {
            let s = k as f64 / 95.0;
            let bump = libm::pow(libm::sin(core::f64::consts::PI * s), 2.0);
            [
                0.02 * bump,
                0.0,
                0.25 - 0.6 * s,
                0.15 + 0.8 * bump,
                -0.1 * bump,
                0.0,
            ]
        })
    }

    /// A walk on an ideal LIP (the CoP tracks the desired one exactly) at
    /// the nominal rate: the controller reaches the end of the walk. Returns
    /// the controller and the final CoM state (world).
    fn walk(stance: Stance, steps: usize) -> (Controller, LipState) {
        walk_with(stance, steps, DoubleSupportCop::Planned, |_| {})
    }

    /// [`walk`] with the double supports' CoP `cop`, `each` called on the
    /// telemetry of every tick.
    fn walk_with(
        stance: Stance,
        steps: usize,
        cop: DoubleSupportCop,
        mut each: impl FnMut(&Telemetry),
    ) -> (Controller, LipState) {
        let params = ControllerParams {
            stance,
            double_support_cop: cop,
            ..ControllerParams::default()
        };
        walk_touching(&GaitParams::default(), params, steps, |t, _| {
            each(t);
            false
        })
    }

    /// [`walk_with`] on the LIP of `gait` with `params`; after a tick whose telemetry and
    /// commands make `touch` true, [`Controller::touch_down`] (a measured
    /// touchdown).
    fn walk_touching(
        gait: &GaitParams,
        params: ControllerParams,
        steps: usize,
        mut touch: impl FnMut(&Telemetry, &Commands) -> bool,
    ) -> (Controller, LipState) {
        let cycle = periodic_cycle(gait).unwrap();
        let samples = swing();
        let mut ctrl = Controller::new(&cycle, steps, &samples, 0.01, params).unwrap();
        let dt = params.dt_s;
        let start = ctrl.path().point(0.0);
        let first = ctrl.schedule().phases()[0];
        let rest = first.to_world(first.initial.com());
        let mut x = LipState::from_array([rest[0], rest[1], 0.0, 0.0]);
        let mut sensors = Sensors {
            injected_rate: 1.0,
            ..Sensors::default()
        };
        sensors.q[..LEG_JOINTS].copy_from_slice(&start);
        sensors.q[LEG_JOINTS..].copy_from_slice(&mirror_leg(&start));
        let mut cmd = Commands::default();
        let limit = (2.0 * ctrl.schedule().duration() / dt) as usize;
        for _ in 0..limit {
            if ctrl.is_done() {
                break;
            }
            sensors.com = x.com();
            sensors.com_velocity = x.com_velocity();
            ctrl.tick(&sensors, &mut cmd);
            let t = ctrl.telemetry();
            if t.phase == Some(PhaseKind::Single) {
                assert_eq!(
                    t.flags & flags::PLANNER_FALLBACK,
                    0,
                    "step {} at {} s",
                    t.step,
                    t.time_s
                );
            }
            assert_eq!(t.flags & flags::DOUBLE_SUPPORT_FALLBACK, 0, "{t:?}");
            assert_eq!(cmd.mode, Mode::Run);
            if touch(t, &cmd) {
                assert!(ctrl.touch_down(), "the swing leg is released");
                assert!(!ctrl.touch_down(), "once");
            }
            x = x.advance(cmd.desired_cop, cycle.omega, dt);
            sensors.cop = cmd.desired_cop;
        }
        assert!(ctrl.is_done(), "the walk did not end");
        (ctrl, x)
    }

    #[test]
    fn staggered_walk_ends_at_rest_between_the_feet() {
        let (ctrl, x) = walk(Stance::Staggered, 10);
        assert_eq!(ctrl.params().stance, Stance::Staggered);
        let f = ctrl.schedule().footsteps();
        assert!((f[1][0] - f[0][0] - ctrl.cycle().params.step_length_m).abs() < 1e-12);
        let last = *ctrl.schedule().phases().last().unwrap();
        assert_eq!(last.kind, PhaseKind::FinalDouble);
        let goal = last.to_world(last.terminal.com());
        let c = x.com();
        let d = libm::hypot(c[0] - goal[0], c[1] - goal[1]);
        assert!(d < 0.01, "CoM {c:?}, rest point {goal:?}: {d} m");
        let v = x.com_velocity();
        assert!(libm::hypot(v[0], v[1]) < 0.02, "{v:?}");
    }

    /// After the walk the controller stands, and its DCM admittance (Eq. 7)
    /// keeps closing the loop about the rest point: a CoM pushed forwards
    /// moves `u_d` forwards of the rest point, under the DCM; at rest it
    /// stays on the rest point. Before, `u_d` sat on the rest point
    /// whatever the CoM did, and the rapier robot fell forwards 1.1 s after
    /// its walk ended.
    #[test]
    fn after_the_walk_the_admittance_catches_a_pushed_com() {
        let (mut ctrl, _) = walk(Stance::Staggered, 2);
        let last = *ctrl.schedule().phases().last().unwrap();
        let rest = last.to_world(last.terminal.com());
        let mut cmd = Commands::default();
        let at = |com: [f64; 2], com_velocity: [f64; 2]| Sensors {
            com,
            com_velocity,
            cop: com,
            injected_rate: 1.0,
            ..Sensors::default()
        };
        ctrl.tick(&at(rest, [0.0; 2]), &mut cmd);
        assert_eq!(cmd.mode, Mode::Stand);
        assert!(ctrl.telemetry().phase.is_none());
        for (u, r) in cmd.desired_cop.iter().zip(rest.iter()) {
            assert!((u - r).abs() < 1e-9, "{:?} vs {rest:?}", cmd.desired_cop);
        }
        // Pushed: 2 cm ahead of the rest point, moving forwards at 0.1 m/s.
        let pushed = [rest[0] + 0.02, rest[1]];
        ctrl.tick(&at(pushed, [0.1, 0.0]), &mut cmd);
        let w = ctrl.cycle().omega;
        let dcm = pushed[0] + 0.1 / w;
        assert_eq!(cmd.mode, Mode::Stand);
        assert!(
            cmd.desired_cop[0] > dcm,
            "u_d {:?}, DCM {dcm}",
            cmd.desired_cop
        );
        assert!((cmd.desired_cop[1] - rest[1]).abs() < 1e-6);
        assert!((ctrl.telemetry().dcm[0] - dcm).abs() < 1e-9);
        // The CoP stays inside the last stance's support polygon.
        let p = last.polygon;
        let local = last.to_local(cmd.desired_cop);
        assert!(p.excess(local) <= ctrl.cycle().params.cop_margin_m + 1e-12);
        // Sensors it cannot trust: hold, `u_d` back on the rest point.
        ctrl.tick(&at([f64::NAN, rest[1]], [0.0; 2]), &mut cmd);
        assert_eq!(cmd.mode, Mode::Hold);
        assert_ne!(ctrl.telemetry().flags & flags::SENSOR_FAULT, 0);
        for (u, r) in cmd.desired_cop.iter().zip(rest.iter()) {
            assert!((u - r).abs() < 1e-9, "{:?} vs {rest:?}", cmd.desired_cop);
        }
    }

    /// A measured touchdown at 87 % of every single support (the committed
    /// gait's first one on rapier), with the committed gait's LIP: the
    /// swing leg is released at once (no guide torque, no swing command)
    /// for the rest of the single support, flagged on each of those ticks;
    /// the reference DCM never jumps, no double support falls back, and the
    /// walk still ends at rest between the feet, with both strategies.
    #[test]
    fn early_touchdowns_release_the_swing_leg_and_the_walk_still_ends_at_rest() {
        for strategy in [Strategy::OnlinePlanning, Strategy::TimeRescaling] {
            let params = ControllerParams {
                stance: Stance::Staggered,
                strategy,
                double_support_cop: DoubleSupportCop::Continuous,
                ..ControllerParams::default()
            };
            let (mut flagged, mut landed, mut jump) = (0, 0, 0.0f64);
            let mut last: Option<Telemetry> = None;
            // The committed gait's LIP (assets/gait/nominal.csv).
            let gait = GaitParams {
                com_height_m: 0.9055,
                cop_origin_x_m: 0.021,
                ..GaitParams::default()
            };
            let (mut ctrl, x) = walk_touching(&gait, params, 4, |t, cmd| {
                if t.flags & flags::EARLY_TOUCHDOWN != 0 {
                    flagged += 1;
                    assert_eq!(t.phase, Some(PhaseKind::Single), "{t:?}");
                    assert_eq!(cmd.swing, None, "{t:?}");
                    assert!(cmd.torque.iter().all(|v| *v == 0.0), "{cmd:?}");
                } else if t.phase == Some(PhaseKind::Single) {
                    assert!(cmd.swing.is_some(), "{t:?}");
                }
                if let Some(l) = last {
                    let d = libm::hypot(
                        t.reference_dcm[0] - l.reference_dcm[0],
                        t.reference_dcm[1] - l.reference_dcm[1],
                    );
                    jump = jump.max(d);
                }
                last = Some(*t);
                let touch = t.phase == Some(PhaseKind::Single)
                    && cmd.swing.is_some()
                    && t.sigma > 0.87 * t.path_length;
                landed += usize::from(touch);
                touch
            });
            assert_eq!(landed, 4, "{strategy:?}");
            // The last 13 % of each path: 0.1-0.2 s of each single support
            // (the swing slows down as it lands).
            assert!((400..=800).contains(&flagged), "{strategy:?}: {flagged}");
            assert!(
                jump < 0.005,
                "{strategy:?}: the reference DCM jumped {jump} m"
            );
            let last = *ctrl.schedule().phases().last().unwrap();
            let goal = last.to_world(last.terminal.com());
            let c = x.com();
            let d = libm::hypot(c[0] - goal[0], c[1] - goal[1]);
            assert!(
                d < 0.01,
                "{strategy:?}: CoM {c:?}, rest point {goal:?}: {d} m"
            );
            assert!(!ctrl.touch_down(), "no single support after the walk");
        }
    }

    #[test]
    fn a_continuous_double_support_cop_never_jumps_and_the_walk_still_ends_at_rest() {
        let mut last: Option<Telemetry> = None;
        let mut worst = (0.0, 0.0);
        let (ctrl, x) = walk_with(Stance::Staggered, 4, DoubleSupportCop::Continuous, |t| {
            if let Some(l) = last {
                let d = libm::hypot(
                    t.reference_cop[0] - l.reference_cop[0],
                    t.reference_cop[1] - l.reference_cop[1],
                );
                if d > worst.0 {
                    worst = (d, t.time_s);
                }
            }
            last = Some(*t);
        });
        // 8.6 cm jumps with the planned CoP; here at most a tick's motion
        // of a 0.2 s transfer.
        assert!(worst.0 < 0.006, "u* jumps {} m at {} s", worst.0, worst.1);
        let last = *ctrl.schedule().phases().last().unwrap();
        let goal = last.to_world(last.terminal.com());
        let c = x.com();
        assert!(
            libm::hypot(c[0] - goal[0], c[1] - goal[1]) < 0.01,
            "{c:?} vs {goal:?}"
        );
    }

    #[test]
    fn side_by_side_walk_still_ends_at_rest() {
        let (ctrl, x) = walk(Stance::SideBySide, 3);
        let last = *ctrl.schedule().phases().last().unwrap();
        let goal = last.to_world(last.terminal.com());
        let c = x.com();
        assert!(
            libm::hypot(c[0] - goal[0], c[1] - goal[1]) < 0.01,
            "{c:?} vs {goal:?}"
        );
    }
}
