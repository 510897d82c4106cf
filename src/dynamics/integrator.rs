//! Hybrid stick/slip integration of the object under a prescribed hand motion.
//!
//! * Stick: the object rides with the hand (eq. 13); each step checks the friction utilization
//!   of the wrench sticking needs and, when it passes 1, bisects for the onset time.
//! * Onset: the initial slip direction is the maximum-dissipation solution
//!   `M Δ + ∇h(Δ) = w_req` ([`crate::friction::GraspLimitSurface::slip_onset`]).
//! * Slip: RK4 on eq. 16-17 with `Γ(vᵢ)` from the state. A step in which the relative twist
//!   would turn back against its direction at the step start is bisected for the instant the
//!   slip stops; there the object re-sticks if the grasp can hold it, or slips the other way.
//!
//! Knots of the hand motion (acceleration jumps) are always step boundaries, so a piecewise
//! polynomial motion with constant slip friction is integrated to round-off.
use std::cell::{Cell, RefCell};

use nalgebra::Vector3;

use super::GraspModel;
use super::hand::{HandState, HandTrajectory};
use super::sliding::{ZERO_SLIP, relative_twist, slip_speed};
use super::sticking::{ObjectState, sticking_wrench, stuck_object};
use crate::error::{Error, Result, check};

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorOptions {
    /// Largest step (s).
    pub step: f64,
    /// Interval between recorded samples (s); 0 records every step.
    pub sample_interval: f64,
}

impl Default for IntegratorOptions {
    fn default() -> Self {
        Self {
            step: 1e-4,
            sample_interval: 0.002,
        }
    }
}

/// Stick or slip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactMode {
    /// The grasp holds: no relative motion.
    Stick,
    /// The contacts slide.
    Slip,
}

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Mode after this instant.
    pub mode: ContactMode,
    /// Object state.
    pub object: ObjectState,
    /// Hand state.
    pub hand: HandState,
    /// Body-frame grasp `r_fᴮ`.
    pub r_b: Vector3<f64>,
}

/// A change of contact mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipEvent {
    /// When (s).
    pub t: f64,
    /// The mode entered.
    pub mode: ContactMode,
    /// The grasp `r_fᴮ` at that instant.
    pub r_b: Vector3<f64>,
}

/// Result of [`simulate`].
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Samples at the requested interval, first and last instant included.
    pub samples: Vec<Sample>,
    /// Every onset and re-stick.
    pub events: Vec<SlipEvent>,
    /// Object state at the final knot.
    pub final_object: ObjectState,
    /// Grasp at the final knot.
    pub final_r_b: Vector3<f64>,
    /// Mode at the final knot.
    pub final_mode: ContactMode,
}

#[derive(Debug, Clone, Copy)]
enum Mode {
    Stick {
        r_b: Vector3<f64>,
    },
    Slip {
        object: ObjectState,
        onset: Option<Vector3<f64>>,
    },
}

/// A hand motion that remembers the states of the last three instants asked for, by exact
/// piece and time: an RK4 step asks for each of its three instants twice and starts where the
/// previous step ended.
struct RecentHand<'a> {
    hand: &'a dyn HandTrajectory,
    recent: RefCell<[Option<(usize, u64, HandState)>; 3]>,
    oldest: Cell<usize>,
}

impl<'a> RecentHand<'a> {
    fn new(hand: &'a dyn HandTrajectory) -> Self {
        Self {
            hand,
            recent: RefCell::new([None; 3]),
            oldest: Cell::new(0),
        }
    }
}

impl HandTrajectory for RecentHand<'_> {
    fn knots(&self) -> Vec<f64> {
        self.hand.knots()
    }

    fn state(&self, piece: usize, t: f64) -> HandState {
        let bits = t.to_bits();
        let found = self
            .recent
            .borrow()
            .iter()
            .flatten()
            .find_map(|&(p, b, hs)| ((p, b) == (piece, bits)).then_some(hs));
        found.unwrap_or_else(|| {
            let hs = self.hand.state(piece, t);
            let i = self.oldest.get();
            self.recent.borrow_mut()[i] = Some((piece, bits, hs));
            self.oldest.set((i + 1) % 3);
            hs
        })
    }
}

struct Integrator<'a> {
    model: &'a dyn GraspModel,
    hand: &'a dyn HandTrajectory,
}

struct Rk4Step {
    end: ObjectState,
    /// Relative twists at stages 2, 3, 4 and at the end.
    stage_nu: [Vector3<f64>; 4],
}

impl Integrator<'_> {
    fn slip_accel(
        &self,
        hand: &HandState,
        object: &ObjectState,
        onset: Option<Vector3<f64>>,
    ) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let (r_f, nu) = relative_twist(object, &hand.q, &hand.qd);
        let direction = match onset {
            Some(d) if slip_speed(self.model, &nu) <= ZERO_SLIP => d,
            _ => nu,
        };
        let m = self.model.mass_matrix();
        let f = self.model.sliding_wrench(&r_f, hand.q.z, &direction)? + self.model.gravity();
        Ok((
            Vector3::new(f.x / m[(0, 0)], f.y / m[(1, 1)], f.z / m[(2, 2)]),
            nu,
        ))
    }

    fn rk4(
        &self,
        piece: usize,
        t: f64,
        y: &ObjectState,
        onset: Option<Vector3<f64>>,
        h: f64,
    ) -> Result<Rk4Step> {
        let eval =
            |tau: f64, s: &ObjectState| self.slip_accel(&self.hand.state(piece, t + tau), s, onset);
        let shift = |s: &ObjectState, dq: &Vector3<f64>, dqd: &Vector3<f64>, c: f64| ObjectState {
            q: s.q + dq * c,
            qd: s.qd + dqd * c,
        };
        let (a1, _) = eval(0.0, y)?;
        let y2 = shift(y, &y.qd, &a1, 0.5 * h);
        let (a2, nu2) = eval(0.5 * h, &y2)?;
        let y3 = shift(y, &y2.qd, &a2, 0.5 * h);
        let (a3, nu3) = eval(0.5 * h, &y3)?;
        let y4 = shift(y, &y3.qd, &a3, h);
        let (a4, nu4) = eval(h, &y4)?;
        let end = ObjectState {
            q: y.q + (y.qd + y2.qd * 2.0 + y3.qd * 2.0 + y4.qd) * (h / 6.0),
            qd: y.qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
        };
        let hand_end = self.hand.state(piece, t + h);
        let (_, nu_end) = relative_twist(&end, &hand_end.q, &hand_end.qd);
        Ok(Rk4Step {
            end,
            stage_nu: [nu2, nu3, nu4, nu_end],
        })
    }

    /// Whether every stage of the step still slips forward along `reference` (M-metric).
    fn keeps_sliding(&self, step: &Rk4Step, reference: &Vector3<f64>) -> bool {
        let m = self.model.mass_matrix();
        let mr = m * reference;
        step.stage_nu.iter().all(|nu| nu.dot(&mr) > 0.0)
    }

    fn utilization(&self, piece: usize, t: f64, r_b: &Vector3<f64>) -> Result<f64> {
        let req = sticking_wrench(self.model, &self.hand.state(piece, t), r_b)?;
        Ok(req.gls.utilization(&req.wrench)?.s)
    }

    /// The mode entered at zero slip: stick at `r_b` if the grasp holds, else slip.
    fn zero_slip_mode(&self, piece: usize, t: f64, r_b: &Vector3<f64>) -> Result<Mode> {
        let hand = self.hand.state(piece, t);
        let req = sticking_wrench(self.model, &hand, r_b)?;
        Ok(
            match req.gls.slip_onset(&self.model.mass_matrix(), &req.wrench)? {
                None => Mode::Stick { r_b: *r_b },
                Some(delta) => Mode::Slip {
                    object: req.object,
                    onset: Some(delta),
                },
            },
        )
    }

    /// A sticking step from `t` to `t1` at grasp `r_b`: to `t1` if the grasp holds there, else
    /// to the onset (bisected) and the mode entered there. (time, mode, the slip event.)
    fn stick_step(
        &self,
        piece: usize,
        t: f64,
        t1: f64,
        r_b: Vector3<f64>,
    ) -> Result<(f64, Mode, Option<SlipEvent>)> {
        if self.utilization(piece, t1, &r_b)? <= 1.0 {
            return Ok((t1, Mode::Stick { r_b }, None));
        }
        let (mut lo, mut hi) = (t, t1);
        while hi - lo > 1e-13 * (1.0 + t.abs()) {
            let mid = 0.5 * (lo + hi);
            if self.utilization(piece, mid, &r_b)? <= 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t = hi;
        let mode = self.zero_slip_mode(piece, t, &r_b)?;
        let event = matches!(mode, Mode::Slip { .. }).then_some(SlipEvent {
            t,
            mode: ContactMode::Slip,
            r_b,
        });
        Ok((t, mode, event))
    }

    /// A slipping step of `h` from `t` (ending at `t1`): RK4 if every stage keeps sliding
    /// forward, else to the instant the slip stops (bisected) and the mode entered there.
    /// `zero_length_events` counts the consecutive stops at the step's start (an error after
    /// eight). (time, mode, the event.)
    #[allow(clippy::too_many_arguments)]
    fn slip_step(
        &self,
        piece: usize,
        t: f64,
        h: f64,
        t1: f64,
        object: ObjectState,
        onset: Option<Vector3<f64>>,
        zero_length_events: &mut usize,
    ) -> Result<(f64, Mode, Option<SlipEvent>)> {
        let hs = self.hand.state(piece, t);
        let (_, nu0) = relative_twist(&object, &hs.q, &hs.qd);
        let reference = match onset {
            Some(d) if slip_speed(self.model, &nu0) <= ZERO_SLIP => d,
            _ => nu0,
        };
        let step = self.rk4(piece, t, &object, onset, h)?;
        if self.keeps_sliding(&step, &reference) {
            *zero_length_events = 0;
            let mode = Mode::Slip {
                object: step.end,
                onset,
            };
            return Ok((t1, mode, None));
        }
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > 1e-13 * (1.0 + t.abs()) {
            let mid = 0.5 * (lo + hi);
            if self.keeps_sliding(&self.rk4(piece, t, &object, onset, mid)?, &reference) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let stopped = if lo > 0.0 {
            self.rk4(piece, t, &object, onset, lo)?.end
        } else {
            object
        };
        let t = t + lo;
        if lo == 0.0 {
            *zero_length_events += 1;
            if *zero_length_events > 8 {
                return Err(Error::SolverFailed {
                    solver: "stick/slip integrator",
                    status: format!("slip cannot start or stop at t = {t} s"),
                });
            }
        }
        let r_b = stopped.relative_pose(&self.hand.state(piece, t).q);
        let mode = self.zero_slip_mode(piece, t, &r_b)?;
        let event = SlipEvent {
            t,
            mode: match mode {
                Mode::Stick { .. } => ContactMode::Stick,
                Mode::Slip { .. } => ContactMode::Slip,
            },
            r_b,
        };
        Ok((t, mode, Some(event)))
    }
}

/// The object, hand and contact mode at `t` in `mode`.
fn state_of(
    hand: &dyn HandTrajectory,
    mode: &Mode,
    piece: usize,
    t: f64,
) -> (ObjectState, HandState, ContactMode) {
    let hs = hand.state(piece, t);
    match mode {
        Mode::Stick { r_b } => (stuck_object(&hs, r_b).0, hs, ContactMode::Stick),
        Mode::Slip { object, .. } => (*object, hs, ContactMode::Slip),
    }
}

/// The samples, one per `interval` (every call with `interval` 0).
struct Recorder<'a> {
    hand: &'a dyn HandTrajectory,
    interval: f64,
    next_sample: f64,
    samples: Vec<Sample>,
}

impl Recorder<'_> {
    /// A sample at `t` if one is due (or `force`).
    fn record(&mut self, mode: &Mode, piece: usize, t: f64, force: bool) {
        if force || t >= self.next_sample - 1e-12 {
            let (object, hs, m) = state_of(self.hand, mode, piece, t);
            self.samples.push(Sample {
                t,
                mode: m,
                object,
                hand: hs,
                r_b: object.relative_pose(&hs.q),
            });
            self.next_sample = t + self.interval;
        }
    }
}

/// Integrates the object from sticking at body-frame grasp `r_b0` (moving with the hand) at
/// the first knot to the last knot of `hand`.
pub fn simulate(
    model: &dyn GraspModel,
    hand: &dyn HandTrajectory,
    r_b0: &Vector3<f64>,
    opts: &IntegratorOptions,
) -> Result<Simulation> {
    check::positive("step", opts.step)?;
    check::non_negative("sample_interval", opts.sample_interval)?;
    check::finite_all("r_b0", r_b0.as_slice())?;
    let knots = hand.knots();
    if knots.len() < 2
        || knots
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(Error::InvalidInput {
            field: "hand trajectory knots".into(),
            value: format!("{knots:?}"),
            limit: "at least two, strictly increasing".into(),
        });
    }
    let hand = &RecentHand::new(hand);
    let it = Integrator { model, hand };
    let mut t = knots[0];
    let mut mode = Mode::Stick { r_b: *r_b0 };
    let mut rec = Recorder {
        hand,
        interval: opts.sample_interval,
        next_sample: t,
        samples: Vec::new(),
    };
    let mut events = Vec::new();
    let mut zero_length_events = 0usize;
    let last_piece = knots.len() - 2;
    for piece in 0..=last_piece {
        let t_end = knots[piece + 1];
        if let Mode::Stick { r_b } = mode
            && it.utilization(piece, t, &r_b)? > 1.0
        {
            mode = it.zero_slip_mode(piece, t, &r_b)?;
            if matches!(mode, Mode::Slip { .. }) {
                events.push(SlipEvent {
                    t,
                    mode: ContactMode::Slip,
                    r_b,
                });
            }
        }
        if piece == 0 {
            rec.record(&mode, piece, t, true);
        }
        while t < t_end {
            let h = (t_end - t).min(opts.step);
            let t1 = if h == t_end - t { t_end } else { t + h };
            let (t_next, mode_next, event) = match mode {
                Mode::Stick { r_b } => it.stick_step(piece, t, t1, r_b)?,
                Mode::Slip { object, onset } => {
                    it.slip_step(piece, t, h, t1, object, onset, &mut zero_length_events)?
                }
            };
            (t, mode) = (t_next, mode_next);
            events.extend(event);
            rec.record(&mode, piece, t, false);
        }
    }
    rec.record(&mode, last_piece, t, true);
    let (final_object, hs, final_mode) = state_of(hand, &mode, last_piece, t);
    Ok(Simulation {
        samples: rec.samples,
        events,
        final_object,
        final_r_b: final_object.relative_pose(&hs.q),
        final_mode,
    })
}
