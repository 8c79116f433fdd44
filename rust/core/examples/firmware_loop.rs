//! A fixed-rate firmware loop around [`CraneController`], against a stand-in hardware layer.
//!
//! The loop itself (`run`) is what an embedded project copies: it is `no_std`-shaped (no
//! allocation, no I/O, no panics; only `core` and this crate), and talks to the crane through
//! the [`Hardware`] trait: read the sensors, command the drives, wait for the next tick. Here
//! the hardware is the simulated crane of this crate (RK4 at the control period, still water),
//! so the example runs on the host, and CI runs it:
//!
//! ```text
//! cargo run --release -p offshore-crane-core --example firmware_loop            # 60 s, TP-SMC
//! cargo run --release -p offshore-crane-core --example firmware_loop -- asmc 60000   # or tp-pd, st-smc, lqi
//! ```
//!
//! With `count` as the first argument it runs the same loop without printing, for instruction
//! counts (`docs/firmware.md`); `count plant N` takes only the N plant steps, so that the
//! difference is the controller's share:
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/firmware_loop count tp-smc 20000
//! ```
#![allow(clippy::print_stdout)]

use core::mem::size_of;
use offshore_crane_core::control::{LawKind, ModelPredictive, MpcSettings};
use offshore_crane_core::disturbance::{advance, StageInputs};
use offshore_crane_core::firmware::{Command, CraneController, Law, SensorReading};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::{CraneParams, Error, State};

/// What the firmware needs from the crane's hardware.
pub trait Hardware {
    /// The sensors' values at this tick (encoders, sway sensor, motion reference unit).
    fn read(&mut self) -> SensorReading;
    /// Commands the drives; they hold the forces until the next call.
    fn drive(&mut self, force: [f64; 3]);
    /// Blocks until the next tick of the fixed-rate timer.
    fn wait_for_tick(&mut self);
    /// What to do when the controller refuses a sample (a sensor fault): here, hold the
    /// drives at their last forces; a real drive would ramp to a safe stop.
    fn fault(&mut self, error: Error);
}

/// The firmware loop: `ticks` samples of the controller, each commanding the drives.
/// Returns the last command (or the default if none succeeded).
pub fn run<H: Hardware>(hardware: &mut H, controller: &mut CraneController, ticks: u64) -> Command {
    let mut last = Command::default();
    for _ in 0..ticks {
        let sensors = hardware.read();
        match controller.update(&sensors) {
            Ok(command) => {
                hardware.drive(command.force);
                last = command;
            }
            Err(e) => hardware.fault(e),
        }
        hardware.wait_for_tick();
    }
    last
}

/// The stand-in hardware: this crate's plant, integrated by RK4 over each tick in still
/// water, with exact sensors.
struct SimulatedCrane {
    plant: CraneParams,
    state: State,
    time: f64,
    dt: f64,
    force: [f64; 3],
    faults: u64,
}

impl Hardware for SimulatedCrane {
    fn read(&mut self) -> SensorReading {
        let q = self.state.q_array();
        let qd = self.state.qd_array();
        SensorReading {
            time: self.time,
            position: [q[0], q[1], q[2]],
            velocity: [qd[0], qd[1], qd[2]],
            sway: [q[3], q[4]],
            sway_rate: [qd[3], qd[4]],
            ship: None,
        }
    }

    fn drive(&mut self, force: [f64; 3]) {
        self.force = force;
    }

    fn wait_for_tick(&mut self) {
        let still = StageInputs::still(&self.plant);
        match advance(
            &self.plant,
            self.dt,
            &self.state,
            &self.force.into(),
            [&still, &still, &still],
        ) {
            Ok(next) => self.state = next,
            Err(_) => self.faults += 1,
        }
        self.time += self.dt;
    }

    fn fault(&mut self, _error: Error) {
        self.faults += 1;
    }
}

/// Any law of the core's table by its name, with its default preset (TP-PD's is "stable");
/// `mpc-worst-case` is the MPC with a tolerance no residual reaches, so that every sample
/// spends its whole iteration budget on every axis, and with the disturbance predicted over
/// the horizon (`wave_period`): its worst case.
fn law(name: &str, model: CraneParams) -> Result<Law, Error> {
    let unknown = Error::Unsupported {
        name: "the law",
        allowed: "tp-smc, asmc, tp-pd, st-smc, lqi, hsmc, mpc, dpf or mpc-worst-case (or plant, with count)",
    };
    if name == "mpc-worst-case" {
        let settings = MpcSettings {
            tolerance: f64::MIN_POSITIVE,
            wave_period: 8.0,
            ..MpcSettings::STANDARD
        };
        return ModelPredictive::new(settings, model).map(Law::Mpc);
    }
    let kind = LawKind::from_name(name).ok_or(unknown)?;
    let default = kind.presets().first().copied().unwrap_or("paper");
    Law::preset(kind, default, model).ok_or(unknown)?
}

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quiet = args.first().map(String::as_str) == Some("count");
    let rest = args.get(usize::from(quiet)..).unwrap_or_default();
    let name = rest.first().map_or("tp-smc", String::as_str);
    let ticks: u64 = rest.get(1).and_then(|s| s.parse().ok()).unwrap_or(60_000);
    let plant = CraneParams::default();
    // The Fig. 5 move, ZVD-shaped at the mean rope length (9 m): impulses 1/4, 1/2, 1/4 at
    // 0, T/2 and T with T = 2 pi sqrt(9 / 9.81) (undamped; a planner computes these).
    let period = 2.0 * core::f64::consts::PI * (9.0f64 / 9.81).sqrt();
    let plan = ShapedQuintic::fig5(15.0, period)?;
    let dt = 1e-3;
    // `count plant` runs no law; the controller is made (with TP-SMC) but never sampled.
    let law_name = if quiet && name == "plant" { "tp-smc" } else { name };
    let mut controller = CraneController::new(law(law_name, plant)?, plan, dt)?;
    let mut crane = SimulatedCrane {
        plant,
        state: State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]),
        time: 0.0,
        dt,
        force: [0.0; 3],
        faults: 0,
    };
    if quiet && name == "plant" {
        // The stand-in crane alone, held by its hoist.
        crane.force = [0.0, 0.0, -plant.payload_mass() * plant.gravity()];
        for _ in 0..ticks {
            crane.wait_for_tick();
        }
        return Ok(());
    }
    let last = run(&mut crane, &mut controller, ticks);
    if quiet {
        return Ok(());
    }
    let q = crane.state.q_array();
    println!(
        "{name}: {ticks} samples at {} Hz, {} faults",
        1.0 / dt,
        crane.faults
    );
    println!("final q = [x, y, l, delta, theta] = {q:?}");
    println!(
        "last command: fx = {:.1} N, fy = {:.1} N, fl = {:.1} N, arrived: {}",
        last.force[0], last.force[1], last.force[2], last.arrived
    );
    println!(
        "memory: CraneController {} bytes (Law {} bytes, ShapedQuintic {} bytes), SensorReading {} bytes, Command {} bytes",
        size_of::<CraneController>(),
        size_of::<Law>(),
        size_of::<ShapedQuintic>(),
        size_of::<SensorReading>(),
        size_of::<Command>()
    );
    if crane.faults > 0 || !last.arrived {
        return Err(Error::NonFiniteResult {
            name: "the firmware loop's run",
        });
    }
    Ok(())
}
