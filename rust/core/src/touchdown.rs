//! Touchdown: when the container's bottom meets a moving deck, located inside an integrator
//! step.
//!
//! Between two step ends the payload's height is the cubic Hermite interpolant of its heights
//! and vertical velocities there (the step's own dense output to O(dt^4): exact for a load
//! lowered at a constant or uniformly accelerating rate); the deck's height is the landing
//! point's generator evaluated directly at any time, exact. The gap
//!
//! ```text
//! g(t) = z_payload(t) - bottom - z_deck(t)
//! ```
//!
//! is found to change sign in the step and its root is bracketed: Newton's steps on g, kept
//! inside the bracket (a bisection whenever a step would leave it), until the bracket or the
//! step is below [`TIME_TOLERANCE`]. Nothing allocates; the caller's deck is a closure.
//!
//! [`LandingWatch`] does this inside a run: it sees every step's state (a recorder's
//! [`record_on`](crate::record::Recorder::record_on)), follows the gap, and reports the
//! touchdown ([`Contact`]) as it happens, so that the run can end there. With
//! [`AfterTouchdown::Hold`] the run goes on and the watch looks for a bounce:
//!
//! * The model has no contact force: after touchdown the payload point goes on as if it hung
//!   free. Its gap below the deck is then, to first order in the sway, the slack of the rope
//!   of a box resting on the deck (the rope's end would hang that far below where the box
//!   sits).
//! * When the gap turns positive again, the deck has fallen away faster than the box can
//!   follow on its rope: the rope goes taut and lifts the box off (a re-lift, located like a
//!   touchdown).
//! * The next touchdown after a re-lift is the re-contact (a bounce, DNV-ST-N001's re-hit),
//!   reported with its own [`Contact`].
//!
//! The contact itself is not modelled (no impact, no friction, no force on the crane from a
//! box resting on the deck): the bounce check says whether and when the box would leave the
//! deck and meet it again, not how hard the crane is then loaded.

use crate::error::Error;
use crate::kinematics::Kinematics;
use crate::params::CraneParams;
use crate::ship::{ShipKinematics, ShipMotion};
use crate::signal::harmonic::HarmonicCursor;
use crate::signal::measured::ShipRecord;
use crate::state::State;

/// The time to which a touchdown is located, s.
pub const TIME_TOLERANCE: f64 = 1e-12;

/// The most iterations the root search takes (bisection alone halves a 1 ms step to 1e-12 s
/// in 30).
const MOST_ITERATIONS: usize = 100;

/// A height and its rate at one instant, m and m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertical {
    /// Height, m (up).
    pub z: f64,
    /// Its rate, m/s.
    pub rate: f64,
}

/// The cubic Hermite interpolant of `a` (at s = 0) and `b` (at s = h) and its slope, at s.
fn hermite(a: &Vertical, b: &Vertical, h: f64, s: f64) -> Vertical {
    let u = s / h;
    let (u2, u3) = (u * u, u * u * u);
    let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
    let h10 = u3 - 2.0 * u2 + u;
    let h01 = -2.0 * u3 + 3.0 * u2;
    let h11 = u3 - u2;
    // d/ds of each basis function (d/du divided by h).
    let d00 = (6.0 * u2 - 6.0 * u) / h;
    let d10 = (3.0 * u2 - 4.0 * u + 1.0) / h;
    let d01 = (-6.0 * u2 + 6.0 * u) / h;
    let d11 = (3.0 * u2 - 2.0 * u) / h;
    Vertical {
        z: h00 * a.z + h10 * h * a.rate + h01 * b.z + h11 * h * b.rate,
        rate: d00 * a.z + d10 * h * a.rate + d01 * b.z + d11 * h * b.rate,
    }
}

/// The instant in `[t0, t0 + dt]` at which the payload, at `start` and `end` of the step (its
/// height and vertical velocity, m and m/s), comes down to `bottom` m above the deck, whose
/// height and rate at any time `deck(t)` gives: `None` unless the gap is positive at the start
/// and at most zero at the end. An error from `deck` is returned as it is.
pub fn locate(
    t0: f64,
    dt: f64,
    start: &Vertical,
    end: &Vertical,
    bottom: f64,
    mut deck: impl FnMut(f64) -> Result<Vertical, Error>,
) -> Result<Option<f64>, Error> {
    let mut gap = |s: f64| -> Result<Vertical, Error> {
        let p = hermite(start, end, dt, s);
        let d = deck(t0 + s)?;
        Ok(Vertical {
            z: p.z - bottom - d.z,
            rate: p.rate - d.rate,
        })
    };
    let (g0, g1) = (gap(0.0)?, gap(dt)?);
    if !(g0.z > 0.0 && g1.z <= 0.0) {
        return Ok(None);
    }
    // The bracket [lo, hi] holds the root: g(lo) > 0 >= g(hi).
    let (mut lo, mut hi) = (0.0, dt);
    let mut s = dt * g0.z / (g0.z - g1.z);
    for _ in 0..MOST_ITERATIONS {
        let g = gap(s)?;
        if g.z > 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let newton = s - g.z / g.rate;
        let next = if newton.is_finite() && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        let done = (next - s).abs() < TIME_TOLERANCE || hi - lo < TIME_TOLERANCE;
        s = next;
        if done {
            break;
        }
    }
    Ok(Some(t0 + s))
}

/// The landing point's displacement from its mean position, in the crane ship's frame (the
/// model's inertial frame): `[x, y, z]`, each `[value, rate, acceleration]` (m, m/s, m/s^2).
pub type Displacement = [[f64; 3]; 3];

/// How the landing point moves.
// One per run, on its stack: a cursor's size (its interval's polynomials) is no burden there,
// and a box would allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum DeckMotion<'a> {
    /// It stays at its mean position (a fixed target, or a test).
    Still,
    /// Its displacement generated by the core's harmonic sums (`sea.LandingPoint.generator`:
    /// the second vessel's waves with each hull's phases).
    Waves(HarmonicCursor<'a, 3>),
    /// The second vessel's measured heave, roll and pitch, and the map `lever` from them to the
    /// point's displacement (first order in the angles: row i gives displacement i as
    /// `lever[i][0] z + lever[i][1] phi + lever[i][2] psi`, and so its rates).
    Record {
        /// The vessel's motion at its own origin.
        record: ShipRecord<'a>,
        /// Displacement per unit of heave, roll and pitch.
        lever: [[f64; 3]; 3],
    },
}

impl DeckMotion<'_> {
    /// The displacement at time t (s).
    pub fn at(&mut self, t: f64) -> Result<Displacement, Error> {
        match self {
            DeckMotion::Still => Ok([[0.0; 3]; 3]),
            DeckMotion::Waves(cursor) => cursor.at(t),
            DeckMotion::Record { record, lever } => {
                let m = record.at(t);
                let by_derivative = [
                    [m.heave, m.roll, m.pitch],
                    [m.heave_rate, m.roll_rate, m.pitch_rate],
                    [m.heave_acceleration, m.roll_acceleration, m.pitch_acceleration],
                ];
                Ok(lever.map(|[a, b, c]| by_derivative.map(|[z, phi, psi]| a * z + b * phi + c * psi)))
            }
        }
    }
}

/// What happens when the container first meets the deck.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AfterTouchdown {
    /// The run ends at the step in which it touched down.
    End,
    /// The run goes on to its end, and the watch looks for a re-lift and a re-contact.
    Hold,
}

/// The container meeting the deck: the instant and the state then.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Contact {
    /// The instant, s (located inside its step to [`TIME_TOLERANCE`]).
    pub time: f64,
    /// The container's vertical velocity minus the deck's, m/s (negative: closing).
    pub relative_velocity: f64,
    /// The deck's vertical velocity, m/s (positive: rising, the harder landing).
    pub deck_velocity: f64,
    /// The payload's horizontal position minus the landing point's, m (the crane ship's x, y).
    pub offset: [f64; 2],
    /// Its rate, m/s.
    pub horizontal_velocity: [f64; 2],
    /// `[delta, theta]`, rad.
    pub sway: [f64; 2],
    /// Their rates, rad/s (between the step's end values: the sway's accelerations are not
    /// among a step's samples).
    pub sway_rate: [f64; 2],
}

/// The payload at one step end: what the touchdown search and the contact need.
#[derive(Clone, Copy, Debug)]
struct Point {
    time: f64,
    position: [f64; 3],
    velocity: [f64; 3],
    sway: [f64; 2],
    sway_rate: [f64; 2],
    /// The gap below the deck's height, m: payload height - bottom - deck height.
    gap: f64,
}

/// Where the watch is in a landing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Not yet touched down.
    Approaching,
    /// Touched down (the gap at most zero: the box on the deck, the rope slack).
    Resting,
    /// Lifted off again after a touchdown, not yet back.
    Lifted,
    /// Nothing more to look for.
    Done,
}

/// A run's watch over a landing on a moving deck (see the module docs). It allocates nothing:
/// its deck's storage is the caller's.
#[derive(Debug)]
pub struct LandingWatch<'a> {
    plant: CraneParams,
    deck: DeckMotion<'a>,
    mean: [f64; 3],
    bottom: f64,
    after: AfterTouchdown,
    previous: Option<Point>,
    phase: Phase,
    touchdown: Option<Contact>,
    relift: Option<f64>,
    recontact: Option<Contact>,
}

impl<'a> LandingWatch<'a> {
    /// A watch for a payload (the rope's end of `plant`'s crane) carrying a container whose
    /// bottom is `bottom` m below the rope's end (> 0), landing on the point at `mean` (m, the
    /// crane ship's frame, at rest) displaced by `deck`.
    pub fn new(
        plant: CraneParams,
        deck: DeckMotion<'a>,
        mean: [f64; 3],
        bottom: f64,
        after: AfterTouchdown,
    ) -> Result<Self, Error> {
        crate::state::check_finite("landing point", &mean)?;
        if !(bottom.is_finite() && bottom > 0.0) {
            return Err(Error::InvalidParameter {
                name: "container height",
                value: bottom,
                allowed: "must be finite and > 0 m (the container's bottom below the rope's end)",
            });
        }
        Ok(LandingWatch {
            plant,
            deck,
            mean,
            bottom,
            after,
            previous: None,
            phase: Phase::Approaching,
            touchdown: None,
            relift: None,
            recontact: None,
        })
    }

    /// The first touchdown, once there has been one.
    pub fn touchdown(&self) -> Option<&Contact> {
        self.touchdown.as_ref()
    }

    /// When the box left the deck again after touching down (a hold only), s.
    pub fn relift(&self) -> Option<f64> {
        self.relift
    }

    /// The touchdown after a re-lift (a bounce), if one came.
    pub fn recontact(&self) -> Option<&Contact> {
        self.recontact.as_ref()
    }

    /// The payload's state at step end `time`.
    fn point(&mut self, time: f64, state: &State, ship: &ShipMotion) -> Result<Point, Error> {
        let k = Kinematics::new(&self.plant, state, &ShipKinematics::new(ship));
        let (p, v) = (k.payload_position, k.payload_velocity);
        let deck = self.deck.at(time)?;
        let [_, _, _, delta, theta] = state.q_array();
        let [_, _, _, ddelta, dtheta] = state.qd_array();
        Ok(Point {
            time,
            position: [p.x, p.y, p.z],
            velocity: [v.x, v.y, v.z],
            sway: [delta, theta],
            sway_rate: [ddelta, dtheta],
            gap: p.z - self.bottom - (self.mean[2] + deck[2][0]),
        })
    }

    /// Watches the run's state at `time` (a step end; the steps in order) on a crane ship
    /// moving as `ship`. `Ok(false)`: the run should end here (it touched down in the step
    /// just taken and the watch ends runs there).
    pub fn observe(&mut self, time: f64, state: &State, ship: &ShipMotion) -> Result<bool, Error> {
        if self.phase == Phase::Done {
            return Ok(true);
        }
        let now = self.point(time, state, ship)?;
        let Some(before) = self.previous.replace(now) else {
            if now.gap <= 0.0 {
                return Err(Error::InvalidParameter {
                    name: "the container's bottom above the deck at the start (m)",
                    value: now.gap,
                    allowed: "must be > 0: a run starts with the container above the deck it lands on",
                });
            }
            return Ok(true);
        };
        match self.phase {
            Phase::Approaching | Phase::Lifted => {
                if let Some(contact) = self.crossing(&before, &now, false)? {
                    if self.phase == Phase::Approaching {
                        self.touchdown = Some(contact);
                        if self.after == AfterTouchdown::End {
                            self.phase = Phase::Done;
                            return Ok(false);
                        }
                        self.phase = Phase::Resting;
                    } else {
                        self.recontact = Some(contact);
                        self.phase = Phase::Done;
                    }
                }
            }
            Phase::Resting => {
                if let Some(contact) = self.crossing(&before, &now, true)? {
                    self.relift = Some(contact.time);
                    self.phase = Phase::Lifted;
                }
            }
            Phase::Done => {}
        }
        Ok(true)
    }

    /// The instant in the step from `a` to `b` at which the gap closes (or, `opening`, opens
    /// again after a touchdown), with the state then; None if it does not.
    fn crossing(&mut self, a: &Point, b: &Point, opening: bool) -> Result<Option<Contact>, Error> {
        let closes = if opening {
            a.gap <= 0.0 && b.gap > 0.0
        } else {
            a.gap > 0.0 && b.gap <= 0.0
        };
        if !closes {
            return Ok(None);
        }
        let dt = b.time - a.time;
        // An opening gap is the closing of its negative: the same search on heights mirrored.
        let sign = if opening { -1.0 } else { 1.0 };
        let (mean_z, deck) = (self.mean[2], &mut self.deck);
        let vertical = |p: &Point| Vertical {
            z: sign * p.position[2],
            rate: sign * p.velocity[2],
        };
        let Some(time) = locate(a.time, dt, &vertical(a), &vertical(b), sign * self.bottom, |t| {
            let [_, _, [z, rate, _]] = deck.at(t)?;
            Ok(Vertical {
                z: sign * (mean_z + z),
                rate: sign * rate,
            })
        })?
        else {
            // The end values say the gap closed but the interpolant does not reach zero in
            // the step (a rounding tie at an end): the step's end is the instant.
            return self.contact(a, b, b.time).map(Some);
        };
        self.contact(a, b, time).map(Some)
    }

    /// The contact at `time` inside the step from `a` to `b`: the payload's position and
    /// velocity from the step's cubic Hermite interpolant, the sway's too, the sway rates
    /// between their end values.
    fn contact(&mut self, a: &Point, b: &Point, time: f64) -> Result<Contact, Error> {
        let h = b.time - a.time;
        let s = time - a.time;
        let u = s / h;
        let along = |y0: f64, d0: f64, y1: f64, d1: f64| {
            hermite(&Vertical { z: y0, rate: d0 }, &Vertical { z: y1, rate: d1 }, h, s)
        };
        let ([ax, ay, az], [avx, avy, avz]) = (a.position, a.velocity);
        let ([bx, by, bz], [bvx, bvy, bvz]) = (b.position, b.velocity);
        let (x, y, z) = (
            along(ax, avx, bx, bvx),
            along(ay, avy, by, bvy),
            along(az, avz, bz, bvz),
        );
        let ([ad, at], [add, adt]) = (a.sway, a.sway_rate);
        let ([bd, bt], [bdd, bdt]) = (b.sway, b.sway_rate);
        let sway = [along(ad, add, bd, bdd).z, along(at, adt, bt, bdt).z];
        let sway_rate = [(1.0 - u) * add + u * bdd, (1.0 - u) * adt + u * bdt];
        let [dx, dy, dz] = self.deck.at(time)?;
        let [mx, my, _] = self.mean;
        Ok(Contact {
            time,
            relative_velocity: z.rate - dz[1],
            deck_velocity: dz[1],
            offset: [x.z - mx - dx[0], y.z - my - dy[0]],
            horizontal_velocity: [x.rate - dx[1], y.rate - dy[1]],
            sway,
            sway_rate,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_for_a_cubic() {
        // z = 1 + 2 s - 3 s^2 + 0.5 s^3 over h = 0.7.
        let z = |s: f64| 1.0 + 2.0 * s - 3.0 * s * s + 0.5 * s * s * s;
        let dz = |s: f64| 2.0 - 6.0 * s + 1.5 * s * s;
        let h = 0.7;
        let (a, b) = (
            Vertical {
                z: z(0.0),
                rate: dz(0.0),
            },
            Vertical { z: z(h), rate: dz(h) },
        );
        for s in [0.0, 0.1, 0.35, 0.69, 0.7] {
            let p = hermite(&a, &b, h, s);
            assert!((p.z - z(s)).abs() < 1e-14, "{s}");
            assert!((p.rate - dz(s)).abs() < 1e-13, "{s}");
        }
    }

    #[test]
    fn a_load_lowered_onto_a_heaving_deck_touches_down_at_the_root() -> Result<(), Error> {
        // The payload at 3 - 0.5 t, the deck at 0.4 sin(1.3 t): the root of
        // 3 - 0.5 t - 0.4 sin(1.3 t) by Newton in f64 from t = 5.
        let (v, a, w) = (0.5, 0.4, 1.3);
        let mut t = 5.0_f64;
        for _ in 0..50 {
            t -= (3.0 - v * t - a * libm::sin(w * t)) / (-v - a * w * libm::cos(w * t));
        }
        let deck = |t: f64| {
            Ok(Vertical {
                z: a * libm::sin(w * t),
                rate: a * w * libm::cos(w * t),
            })
        };
        let dt = 1e-3;
        let k = (t / dt) as usize;
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let payload = |t: f64| Vertical {
            z: 3.0 - v * t,
            rate: -v,
        };
        let found = locate(t0, dt, &payload(t0), &payload(t1), 0.0, deck)?;
        let found = found.ok_or(Error::NonFiniteResult { name: "no touchdown" })?;
        assert!((found - t).abs() < 1e-12, "{found} against {t}");
        // Not in the step before.
        let earlier = locate(t0 - dt, dt, &payload(t0 - dt), &payload(t0), 0.0, deck)?;
        assert_eq!(earlier, None);
        Ok(())
    }

    use crate::signal::harmonic::{CursorState, Harmonic, HarmonicSum, PhasorSlot};

    /// The deck heaving as `a sin(w t)` (one component: Re(-i a e^{i w t})).
    fn heaving(a: f64, w: f64) -> [Harmonic<3>; 1] {
        [Harmonic {
            omega: w,
            weight: [[0.0, 0.0], [0.0, 0.0], [0.0, -a]],
        }]
    }

    /// The crane at rest with its rope straight down at length l, paying out at rate v.
    fn hanging(l: f64, v: f64) -> State {
        State::new([0.0, 0.0, l, 0.0, 0.0], [0.0, 0.0, v, 0.0, 0.0])
    }

    /// Newton's root of f in f64 from t.
    fn root(mut t: f64, f: impl Fn(f64) -> (f64, f64)) -> f64 {
        for _ in 0..60 {
            let (g, dg) = f(t);
            t -= g / dg;
        }
        t
    }

    #[test]
    fn the_watch_ends_a_run_at_the_analytic_touchdown() -> Result<(), Error> {
        // The issue's constructed case: a load paid out at 0.4 m/s from 9 m below a 10 m
        // trolley (payload at 1 - 0.4 t m) over a deck at 0.3 sin(0.9 t) m, a 0.5 m box.
        let (a, w, v, bottom) = (0.3, 0.9, 0.4, 0.5);
        let components = heaving(a, w);
        let mut store = [PhasorSlot::EMPTY; 1];
        let mut state = CursorState::EMPTY;
        let cursor = HarmonicCursor::new(HarmonicSum::new(&components)?, &mut store, &mut state)?;
        let plant = CraneParams::PAPER;
        let mut watch = LandingWatch::new(
            plant,
            DeckMotion::Waves(cursor),
            [0.0, 0.0, 0.0],
            bottom,
            AfterTouchdown::End,
        )?;
        let exact = root(1.0, |t| {
            (
                plant.height() - (9.0 + v * t) - bottom - a * libm::sin(w * t),
                -v - a * w * libm::cos(w * t),
            )
        });
        let dt = 1e-3;
        let mut ended = None;
        for k in 0..3000 {
            let t = k as f64 * dt;
            if !watch.observe(t, &hanging(9.0 + v * t, v), &ShipMotion::STILL)? {
                ended = Some(k);
                break;
            }
        }
        let contact = *watch
            .touchdown()
            .ok_or(Error::NonFiniteResult { name: "no touchdown" })?;
        // The located instant: the payload's Hermite is exact for a linear descent, the deck's
        // generator within 1.6e-12 of the sine (module docs of `harmonic`): the issue asks 1e-9 s.
        assert!(
            (contact.time - exact).abs() < 1e-9,
            "{} against {exact}",
            contact.time
        );
        assert_eq!(ended, Some((exact / dt).ceil() as usize));
        let deck_rate = a * w * libm::cos(w * exact);
        assert!((contact.deck_velocity - deck_rate).abs() < 1e-9);
        assert!((contact.relative_velocity - (-v - deck_rate)).abs() < 1e-9);
        assert_eq!(contact.offset, [0.0, 0.0]);
        assert_eq!(contact.sway, [0.0, 0.0]);
        Ok(())
    }

    #[test]
    fn a_hold_finds_the_relift_and_the_recontact_of_a_box_over_a_heaving_deck() -> Result<(), Error> {
        // The box held with its bottom at 0.1 m over a deck at 0.3 sin(w t): it touches at
        // sin(w t) = 1/3, the deck falls away from it at the symmetric instant, and comes back a
        // period after the first touch.
        let (a, w, bottom) = (0.3, 1.1, 1.0);
        let plant = CraneParams::PAPER;
        let l = plant.height() - bottom - 0.1;
        let components = heaving(a, w);
        let mut store = [PhasorSlot::EMPTY; 1];
        let mut state = CursorState::EMPTY;
        let cursor = HarmonicCursor::new(HarmonicSum::new(&components)?, &mut store, &mut state)?;
        let mut watch = LandingWatch::new(
            plant,
            DeckMotion::Waves(cursor),
            [0.0, 0.0, 0.0],
            bottom,
            AfterTouchdown::Hold,
        )?;
        let dt = 1e-3;
        for k in 0..12_000 {
            assert!(watch.observe(k as f64 * dt, &hanging(l, 0.0), &ShipMotion::STILL)?);
        }
        let first = libm::asin(0.1 / a) / w;
        let off = (core::f64::consts::PI - libm::asin(0.1 / a)) / w;
        let again = first + 2.0 * core::f64::consts::PI / w;
        let touch = watch.touchdown().map(|c| c.time);
        let back = watch.recontact().map(|c| c.time);
        // To 1e-9 s as the touchdown (the deck's generator to 1.6e-12, the gap's slope
        // a w cos > 0.2 m/s there).
        for (found, exact) in [(touch, first), (watch.relift(), off), (back, again)] {
            let found = found.ok_or(Error::NonFiniteResult {
                name: "missing event",
            })?;
            assert!((found - exact).abs() < 1e-9, "{found} against {exact}");
        }
        Ok(())
    }

    #[test]
    fn a_measured_deck_moves_by_its_lever_arms() -> Result<(), Error> {
        // A record of heave 0.2 + 0.1 t, roll 0.01 t, pitch -0.02 t (linear: the record's
        // interpolation is exact) and a point 3 m aft, 2 m to port, 4 m up on a vessel heading
        // as the crane ship: displacement (psi h, -phi h, z + phi y - psi x).
        let times = [0.0, 1.0, 2.0];
        let row = |t: f64| {
            ShipMotion::from_array([
                0.2 + 0.1 * t,
                0.1,
                0.0,
                0.01 * t,
                0.01,
                0.0,
                -0.02 * t,
                -0.02,
                0.0,
            ])
        };
        let rows = [row(0.0), row(1.0), row(2.0)];
        let (x, y, h) = (-3.0, 2.0, 4.0);
        let lever = [[0.0, 0.0, h], [0.0, -h, 0.0], [1.0, y, -x]];
        let mut deck = DeckMotion::Record {
            record: ShipRecord::new(&times, &rows)?,
            lever,
        };
        let t = 1.25;
        let [dx, dy, dz] = deck.at(t)?;
        let (z, phi, psi) = (0.2 + 0.1 * t, 0.01 * t, -0.02 * t);
        assert!((dx[0] - psi * h).abs() < 1e-15);
        assert!((dy[0] + phi * h).abs() < 1e-15);
        assert!((dz[0] - (z + phi * y - psi * x)).abs() < 1e-15);
        assert!((dz[1] - (0.1 + 0.01 * y + 0.02 * x)).abs() < 1e-15);
        Ok(())
    }

    #[test]
    fn a_container_of_no_height_is_refused() {
        let made = LandingWatch::new(
            CraneParams::PAPER,
            DeckMotion::Still,
            [0.0; 3],
            0.0,
            AfterTouchdown::End,
        );
        assert!(matches!(
            made,
            Err(Error::InvalidParameter {
                name: "container height",
                ..
            })
        ));
    }
}
