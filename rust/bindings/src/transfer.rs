//! Landing on a moving deck from Python: `Landing`, the core's touchdown watch
//! (`touchdown::LandingWatch`) as a run takes it (`RunDescription(landing=...)`), and the same
//! watch over a recorded track (`watch_landing`, `offshore_crane.transfer`).

use crate::arrays::{array, table, FloatArray};
use crate::errors::{invalid, to_py};
use crate::hardware::channels;
use crate::params::PyCraneParams;
use crate::sources::{CursorStorage, PyShipRecord, PyWaveMotion};
use offshore_crane_core::sensor::{Channel, MotionUnits};
use offshore_crane_core::signal::harmonic::Harmonic;
use offshore_crane_core::signal::measured::ShipRecord;
use offshore_crane_core::touchdown::{AfterTouchdown, Contact, DeckMotion, LandingWatch};
use offshore_crane_core::{CraneParams, EquationsOfMotion, Error, ShipMotion, State};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// How the landing point moves, owned.
#[derive(Clone, Debug)]
pub(crate) enum OwnedDeck {
    Still,
    Waves(Arc<Vec<Harmonic<3>>>),
    Record {
        times: Arc<Vec<f64>>,
        rows: Arc<Vec<ShipMotion>>,
        lever: [[f64; 3]; 3],
    },
}

/// A landing as a run owns it.
#[derive(Clone, Debug)]
pub(crate) struct OwnedLanding {
    deck: OwnedDeck,
    mean: [f64; 3],
    bottom: f64,
    after: AfterTouchdown,
}

impl OwnedLanding {
    /// Storage for the deck's generator (empty unless it is one).
    pub(crate) fn storage(&self) -> CursorStorage<3> {
        match &self.deck {
            OwnedDeck::Waves(c) => CursorStorage::new(c.len()),
            OwnedDeck::Still | OwnedDeck::Record { .. } => CursorStorage::default(),
        }
    }

    /// Checks that a measured deck covers `[start, end]` (s; a generated one covers any time).
    pub(crate) fn check_span(&self, start: f64, end: f64) -> Result<(), Error> {
        match &self.deck {
            OwnedDeck::Record { times, rows, .. } => ShipRecord::new(times, rows)?.check(start, end),
            OwnedDeck::Still | OwnedDeck::Waves(_) => Ok(()),
        }
    }

    /// The core's watch over this landing, on `store` (from [`OwnedLanding::storage`]).
    pub(crate) fn watch<'a>(
        &'a self,
        plant: CraneParams,
        store: &'a mut CursorStorage<3>,
    ) -> Result<LandingWatch<'a>, Error> {
        let deck = match &self.deck {
            OwnedDeck::Still => DeckMotion::Still,
            OwnedDeck::Waves(c) => DeckMotion::Waves(store.cursor(c)?),
            OwnedDeck::Record { times, rows, lever } => DeckMotion::Record {
                record: ShipRecord::new(times, rows)?,
                lever: *lever,
            },
        };
        LandingWatch::new(plant, deck, self.mean, self.bottom, self.after)
    }
}

/// A landing on a moving deck, for a run to watch (``RunDescription(landing=...)``) or a
/// recorded track (:func:`watch_landing`).
///
/// Parameters (keywords)
/// ---------------------
/// mean : (3,) array, m
///     The landing point with both vessels at rest, in the crane ship's frame.
/// container_height : float, m
///     How far the container's bottom is below the rope's end (> 0).
/// deck : None, WaveMotion or ShipRecord
///     The point's displacement: None (it stays at ``mean``), a ``WaveMotion`` of the
///     displacement itself (channels x, y, z: ``sea.LandingPoint.generator``), or the second
///     vessel's measured motion, with ``lever``.
/// lever : (3, 3) array, optional
///     With a ``ShipRecord``: row i maps (heave, roll, pitch) to displacement i.
/// on_touchdown : "end" or "hold"
///     Whether the run ends at touchdown, or goes on and looks for a re-lift and a re-contact.
#[pyclass(frozen, module = "offshore_crane._core", name = "Landing")]
pub(crate) struct PyLanding {
    pub(crate) inner: OwnedLanding,
}

#[pymethods]
impl PyLanding {
    #[new]
    #[pyo3(signature = (*, mean, container_height, deck=None, lever=None, on_touchdown="end"))]
    fn new(
        mean: FloatArray<'_>,
        container_height: f64,
        deck: Option<Bound<'_, PyAny>>,
        lever: Option<FloatArray<'_>>,
        on_touchdown: &str,
    ) -> PyResult<Self> {
        let mean = crate::arrays::vector::<3>("mean", &mean)?;
        let after = match on_touchdown {
            "end" => AfterTouchdown::End,
            "hold" => AfterTouchdown::Hold,
            other => {
                return Err(invalid(format!(
                    "on_touchdown = {other:?} is not allowed: must be 'end' or 'hold'"
                )))
            }
        };
        let lever = lever
            .map(|l| -> PyResult<[[f64; 3]; 3]> {
                let rows = table::<3>("lever", &l, Some(3))?;
                let mut out = [[0.0; 3]; 3];
                for (slot, row) in out.iter_mut().zip(rows) {
                    *slot = row;
                }
                if let Some((i, bad)) = out.iter().flatten().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(invalid(format!(
                        "lever[{}][{}] = {bad:?} is not allowed: must be finite",
                        i / 3,
                        i % 3
                    )));
                }
                Ok(out)
            })
            .transpose()?;
        let deck = match (deck, lever) {
            (None, None) => OwnedDeck::Still,
            (Some(d), lever) => match (d.cast::<PyWaveMotion>(), d.cast::<PyShipRecord>(), lever) {
                (Ok(w), _, None) => OwnedDeck::Waves(Arc::clone(&w.get().components)),
                (_, Ok(r), Some(lever)) => OwnedDeck::Record {
                    times: Arc::clone(&r.get().times),
                    rows: Arc::clone(&r.get().rows),
                    lever,
                },
                (Ok(_), _, Some(_)) => {
                    return Err(invalid(
                        "lever is not allowed with a WaveMotion deck: its channels are the displacement itself".to_string(),
                    ))
                }
                (_, Ok(_), None) => {
                    return Err(invalid(
                        "a ShipRecord deck needs lever, the (3, 3) map from the vessel's heave, roll and pitch to the point's displacement".to_string(),
                    ))
                }
                _ => {
                    return Err(invalid(
                        "deck must be None, a WaveMotion or a ShipRecord".to_string(),
                    ))
                }
            },
            (None, Some(_)) => {
                return Err(invalid(
                    "lever is only allowed with a ShipRecord deck".to_string(),
                ))
            }
        };
        let inner = OwnedLanding {
            deck,
            mean,
            bottom: container_height,
            after,
        };
        // Checked now (the container's height, the point, the deck's generator or record).
        let mut store = inner.storage();
        inner
            .watch(CraneParams::PAPER, &mut store)
            .map_err(|e| to_py(e, "landing"))?;
        Ok(PyLanding { inner })
    }

    /// ``"end"`` or ``"hold"``.
    #[getter]
    fn on_touchdown(&self) -> &'static str {
        match self.inner.after {
            AfterTouchdown::End => "end",
            AfterTouchdown::Hold => "hold",
        }
    }

    fn __repr__(&self) -> String {
        let deck = match &self.inner.deck {
            OwnedDeck::Still => "still",
            OwnedDeck::Waves(_) => "waves",
            OwnedDeck::Record { .. } => "record",
        };
        format!(
            "Landing(mean={:?}, container_height={:?}, deck={deck}, on_touchdown={:?})",
            self.inner.mean,
            self.inner.bottom,
            self.on_touchdown()
        )
    }
}

/// What a landing watch found, for Python.
pub(crate) struct LandingReport {
    pub(crate) touchdown: Option<Contact>,
    pub(crate) relift: Option<f64>,
    pub(crate) recontact: Option<Contact>,
}

impl LandingReport {
    pub(crate) fn of(watch: &LandingWatch<'_>) -> Self {
        LandingReport {
            touchdown: watch.touchdown().copied(),
            relift: watch.relift(),
            recontact: watch.recontact().copied(),
        }
    }
}

/// A contact as a dict of plain numbers (``transfer.Touchdown``'s fields).
pub(crate) fn contact_dict<'py>(py: Python<'py>, c: &Contact) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", c.time)?;
    d.set_item("relative_velocity", c.relative_velocity)?;
    d.set_item("deck_velocity", c.deck_velocity)?;
    d.set_item("offset", (c.offset[0], c.offset[1]))?;
    d.set_item(
        "horizontal_velocity",
        (c.horizontal_velocity[0], c.horizontal_velocity[1]),
    )?;
    d.set_item("sway", (c.sway[0], c.sway[1]))?;
    d.set_item("sway_rate", (c.sway_rate[0], c.sway_rate[1]))?;
    Ok(d)
}

/// ``(touchdown, relift_time, recontact)`` as Python values (dicts of a contact, or None).
pub(crate) type PyReport<'py> = (
    Option<Bound<'py, PyDict>>,
    Option<f64>,
    Option<Bound<'py, PyDict>>,
);

impl LandingReport {
    pub(crate) fn to_python<'py>(&self, py: Python<'py>) -> PyResult<PyReport<'py>> {
        Ok((
            self.touchdown.as_ref().map(|c| contact_dict(py, c)).transpose()?,
            self.relift,
            self.recontact.as_ref().map(|c| contact_dict(py, c)).transpose()?,
        ))
    }
}

/// The landing watch over a recorded track: the crane ``plant`` at ``q``, ``qd`` ((N, 5))
/// every ``dt`` from ``t0``, on a crane ship moving as ``ship`` ((N, 9) at the same instants,
/// or None for still water). Returns ``(touchdown, relift_time, recontact)``: each contact a
/// dict (``time``, ``relative_velocity``, ``deck_velocity``, ``offset``,
/// ``horizontal_velocity``, ``sway``, ``sway_rate``) or None. The same watch as a run's, so a
/// track recorded at every step gives what the run itself found.
#[pyfunction]
#[pyo3(signature = (landing, plant, t0, dt, q, qd, ship=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn watch_landing<'py>(
    py: Python<'py>,
    landing: PyRef<'_, PyLanding>,
    plant: PyRef<'_, PyCraneParams>,
    t0: f64,
    dt: f64,
    q: FloatArray<'_>,
    qd: FloatArray<'_>,
    ship: Option<FloatArray<'_>>,
) -> PyResult<PyReport<'py>> {
    if !t0.is_finite() {
        return Err(invalid(format!("t0 = {t0:?} is not allowed: must be finite")));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid(format!(
            "dt = {dt:?} is not allowed: must be finite and > 0 s"
        )));
    }
    let q = table::<5>("q", &q, None)?;
    let qd = table::<5>("qd", &qd, Some(q.len()))?;
    let ship = ship.map(|s| table::<9>("ship", &s, Some(q.len()))).transpose()?;
    if q.len() < 2 {
        return Err(invalid(format!(
            "q and qd must have at least 2 rows (one step); got {}",
            q.len()
        )));
    }
    let end = t0 + dt * (q.len() - 1) as f64;
    if !end.is_finite() {
        return Err(invalid(format!(
            "t0 = {t0:?} and dt = {dt:?} over {} rows end at t = {end:?}: the times must stay finite",
            q.len()
        )));
    }
    landing
        .inner
        .check_span(t0, end)
        .map_err(|e| to_py(e, "landing"))?;
    let mut store = landing.inner.storage();
    let mut watch = landing
        .inner
        .watch(plant.inner, &mut store)
        .map_err(|e| to_py(e, "landing"))?;
    for (k, (q, qd)) in q.iter().zip(&qd).enumerate() {
        let motion = ship
            .as_ref()
            .and_then(|s| s.get(k))
            .map_or(ShipMotion::STILL, |row| ShipMotion::from_array(*row));
        let state = State::new(*q, *qd);
        // The model's checks of a state (finite, a rope, |theta| below pi/2) and of the ship.
        EquationsOfMotion::new(&plant.inner, &state, &motion).map_err(|e| to_py(e, &format!("row {k}")))?;
        let go_on = watch
            .observe(t0 + dt * k as f64, &state, &motion)
            .map_err(|e| to_py(e, "landing"))?;
        if !go_on {
            break;
        }
    }
    LandingReport::of(&watch).to_python(py)
}

/// What a relative-motion compensation's two motion reference units read (the core's sensor
/// model, `sensor::MotionUnits`): the crane ship's motion ``crane`` and the second vessel's
/// ``second`` ((K, 9) each, ``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`` at K samples),
/// each channel through its ``(noise_std, bias, resolution)`` (``crane_channels``,
/// ``second_channels``: (9, 3)), the noise from ``seed``, drawn sample by sample (the crane
/// ship's nine channels, then the second vessel's). Returns the two readings, (K, 9) each.
#[pyfunction]
#[pyo3(signature = (crane_channels, second_channels, seed, crane, second))]
pub(crate) fn read_motion_units<'py>(
    py: Python<'py>,
    crane_channels: FloatArray<'_>,
    second_channels: FloatArray<'_>,
    seed: u64,
    crane: FloatArray<'_>,
    second: FloatArray<'_>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let units = |name: &str, a: &FloatArray<'_>| -> PyResult<[Channel; 9]> {
        let rows = table::<3>(name, a, Some(9))?;
        let column = |j: usize| -> [f64; 9] {
            core::array::from_fn(|i| rows.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0))
        };
        Ok(channels(column(0), column(1), column(2)))
    };
    let mut mru = MotionUnits::new(
        units("crane_channels", &crane_channels)?,
        units("second_channels", &second_channels)?,
        seed,
    )
    .map_err(|e| to_py(e, "motion reference units"))?;
    let crane = table::<9>("crane", &crane, None)?;
    let second = table::<9>("second", &second, Some(crane.len()))?;
    let (mut a, mut b) = (
        Vec::with_capacity(9 * crane.len()),
        Vec::with_capacity(9 * crane.len()),
    );
    for (k, (c, s)) in crane.iter().zip(&second).enumerate() {
        let (c, s) = (ShipMotion::from_array(*c), ShipMotion::from_array(*s));
        for (m, name) in [(&c, "crane"), (&s, "second")] {
            m.validate().map_err(|e| to_py(e, &format!("{name}[{k}]")))?;
        }
        let (rc, rs) = mru.read(&c, &s);
        a.extend(rc.to_array());
        b.extend(rs.to_array());
    }
    let n = crane.len();
    Ok((array(py, a, &[n, 9])?, array(py, b, &[n, 9])?))
}
