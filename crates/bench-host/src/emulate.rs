//! The emulated bench apart from its pseudo-terminal: the mock bench a robot and a plant
//! choice give ([`mock_config`], what `cpgwalk emulate` and `run --device mock` build), the
//! faults a test injects by time ([`Faults`]) or by command ([`Command`]), the stray bytes of
//! a noisy line ([`StrayBytes`]), the baud rate's pace ([`LinePace`]) and the bench that
//! varies from trial to trial ([`Variation`]).
//!
//! Faults by time, each at `T` seconds after the start (`--fault KIND=T`): `silent=T` stops
//! answering (the pty stays open), `disconnect=T` closes the pty and exits, `garbage=T` sends
//! 24 stray bytes (0x00–0x7F, which no message starts with) between messages every 10 ms,
//! `stuck-sensor=T` freezes the IR reading, `boot=T` stays silent until `T` and only then
//! boots (sends the banner and answers), like an Uno whose bootloader takes long.
//!
//! Faults at a moment of your choosing are commands, one a line: `silent S` stops answering
//! for `S` seconds from now (then it answers again, as a board that browned out and recovered
//! would not, but a bus with a loose connector does); a test that knows when a trial runs
//! uses it to fault exactly that trial. `bench FILE` switches the dynamic plant to that bench
//! file from now on (a damage scenario of `benches/damage/` starting mid-run; the carriage and
//! the leg keep their state, `MockBench::set_dynamics`).

use std::path::PathBuf;
use std::str::FromStr;

use bench_io::Protocol;
use bench_io::mock::{MockConfig, Plant};
use dynamics::{Bench, BenchError, BenchRanges};
use gait::{Model, RobotFile};

/// A plant choice the mock bench cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MockPlantError {
    /// The kinetic plant was asked for a two-leg robot.
    #[error(
        "--plant dynamic and --bench choose the mock bench's kinetic plant, which has one leg \
         so far (the simulator's kinetic model has two: `cpgwalk simulate --model dynamic`): \
         the two-leg robot {0:?} runs on the kinematic plant (drop them, or give --plant \
         kinematic)"
    )]
    TwoLegsDynamic(String),
    /// A dynamics bench was given with the kinematic plant.
    #[error("--bench describes the dynamic plant; drop it or drop --plant kinematic")]
    BenchWithKinematic,
}

/// The mock bench of `protocol`'s servos and `robot`'s legs (its geometry, if its file has
/// one) on the plant chosen: the dynamic plant by default (on `bench`, else the nominal
/// bench), or `Model::Kinematic`. A two-leg robot runs on the kinematic two-leg plant: the
/// dynamic plant, which has one leg, is an error, as is a bench with the kinematic plant.
///
/// # Errors
/// A [`MockPlantError`] naming the choice to drop.
pub fn mock_config(
    protocol: Protocol,
    seed: u64,
    plant: Option<Model>,
    bench: Option<Bench>,
    robot: &RobotFile,
) -> Result<MockConfig, MockPlantError> {
    let mut config = MockConfig::for_protocol(protocol, seed);
    if let Some(geometry) = robot.geometry {
        config.leg = geometry;
    }
    if let [first, second] = robot.robot.legs() {
        if plant == Some(Model::Dynamic) || bench.is_some() {
            return Err(MockPlantError::TwoLegsDynamic(
                robot.robot.name().as_str().to_owned(),
            ));
        }
        return Ok(config.two_legs([first.hip_x, second.hip_x]));
    }
    match (plant.unwrap_or(Model::Dynamic), bench) {
        (Model::Kinematic, Some(_)) => Err(MockPlantError::BenchWithKinematic),
        (Model::Kinematic, None) => Ok(config.kinematic()),
        (Model::Dynamic, None) => Ok(config),
        (Model::Dynamic, Some(b)) => Ok(config.with_dynamics(b)),
    }
}

/// When each fault starts (s after the start), if it is injected.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct Faults {
    /// Stop answering (the pty stays open).
    pub silent: Option<f64>,
    /// Close the pty and end.
    pub disconnect: Option<f64>,
    /// Send stray bytes between messages every 10 ms.
    pub garbage: Option<f64>,
    /// Freeze the IR reading.
    pub stuck_sensor: Option<f64>,
    /// Stay silent until then, and only then boot.
    pub boot: Option<f64>,
}

/// A `--fault` that is not `KIND=SECONDS` of a known kind.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultError {
    /// No `=`.
    #[error("--fault {0}: write KIND=SECONDS, e.g. --fault disconnect=1.5")]
    Form(String),
    /// The time is not a finite number of seconds ≥ 0.
    #[error("--fault {spec}: {time:?} is not a time in seconds")]
    Time {
        /// The whole spec.
        spec: String,
        /// Its time.
        time: String,
    },
    /// An unknown kind.
    #[error("--fault {0}: unknown fault; use silent, disconnect, garbage, stuck-sensor or boot")]
    Kind(String),
}

impl Faults {
    /// The faults of `specs`, each `KIND=SECONDS` (a later one of a kind wins).
    ///
    /// # Errors
    /// The first spec that is not one, as a [`FaultError`].
    pub fn parse(specs: &[String]) -> Result<Self, FaultError> {
        let mut faults = Self::default();
        for spec in specs {
            let (kind, t) = spec
                .split_once('=')
                .ok_or_else(|| FaultError::Form(spec.clone()))?;
            let t: f64 = t
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite() && *t >= 0.0)
                .ok_or_else(|| FaultError::Time {
                    spec: spec.clone(),
                    time: t.to_owned(),
                })?;
            let slot = match kind {
                "silent" => &mut faults.silent,
                "disconnect" => &mut faults.disconnect,
                "garbage" => &mut faults.garbage,
                "stuck-sensor" => &mut faults.stuck_sensor,
                "boot" => &mut faults.boot,
                other => return Err(FaultError::Kind(other.to_owned())),
            };
            *slot = Some(t);
        }
        Ok(faults)
    }
}

/// Whether a fault starting `at` (if injected) has started at `t`.
pub fn reached(at: Option<f64>, t: f64) -> bool {
    at.is_some_and(|at| t >= at)
}

/// A fault command, one a line on the emulator's stdin.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// `silent S`: stop answering for `S` seconds (0 to 3600) from now.
    Silent(f64),
    /// `bench FILE`: switch the dynamic plant to this bench file (the rest of the line,
    /// which may hold spaces).
    Bench(PathBuf),
}

/// A line that is no [`Command`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown command {0:?}: use `silent SECONDS` or `bench FILE`")]
pub struct UnknownCommand(pub String);

impl FromStr for Command {
    type Err = UnknownCommand;
    fn from_str(line: &str) -> Result<Self, Self::Err> {
        let unknown = || UnknownCommand(line.to_owned());
        let trimmed = line.trim();
        if let Some(path) = trimmed.strip_prefix("bench ") {
            let path = path.trim();
            return (!path.is_empty())
                .then(|| Self::Bench(path.into()))
                .ok_or_else(unknown);
        }
        let mut words = trimmed.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("silent"), Some(s), None) => s
                .parse()
                .ok()
                .filter(|s: &f64| s.is_finite() && *s >= 0.0 && *s <= 3600.0)
                .map(Self::Silent)
                .ok_or_else(unknown),
            _ => Err(unknown()),
        }
    }
}

/// Stray data bytes (bit 7 clear, which no Firmata or Dynamixel message starts with) from a
/// seeded xorshift32, as a noisy line sends between messages.
#[derive(Debug, Clone)]
pub struct StrayBytes(u32);

impl StrayBytes {
    /// Bytes seeded by `seed`.
    pub fn new(seed: u64) -> Self {
        Self(0x2545_F491 ^ (seed as u32))
    }

    /// The next stray byte (0x00–0x7F).
    pub fn next_byte(&mut self) -> u8 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 & 0x7F) as u8
    }
}

/// A serial line's pace, which a pty ignores: a byte takes 10 bit times at the baud rate, and
/// what the line did not use carries over for at most 50 ms (plus 64 bytes).
#[derive(Debug, Clone, Copy)]
pub struct LinePace {
    bytes_per_s: f64,
    budget: f64,
}

impl LinePace {
    /// A line at `baud` bits per second, nothing yet to send.
    pub fn new(baud: u32) -> Self {
        Self {
            bytes_per_s: f64::from(baud) / 10.0,
            budget: 0.0,
        }
    }

    /// After `dt_s` more seconds, how many of `queued` bytes may go now.
    pub fn allow(&mut self, dt_s: f64, queued: usize) -> usize {
        self.budget = (self.budget + dt_s * self.bytes_per_s).min(self.bytes_per_s * 0.05 + 64.0);
        queued.min(self.budget as usize)
    }

    /// `n` bytes went out.
    pub fn sent(&mut self, n: usize) {
        self.budget -= n as f64;
    }
}

/// A bench that varies from trial to trial (wear, temperature, a battery running down):
/// every `every` seconds a bench drawn anew from `ranges` around `nominal`
/// (`gait::robust::draw_benches`, seeded by the seed and the draw's number).
#[derive(Debug, Clone)]
pub struct Variation {
    /// Seconds between draws (positive).
    pub every: f64,
    /// The bench drawn around: the plant's own, or the one a `bench FILE` command switched to.
    pub nominal: Bench,
    /// The ranges drawn from.
    pub ranges: BenchRanges,
    /// The seed.
    pub seed: u64,
    /// Benches drawn so far.
    pub draws: u64,
}

/// Why a variation cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VariationError {
    /// Not a positive number of seconds.
    #[error("--vary-every {0} must be a positive number of seconds")]
    Every(f64),
    /// The kinematic plant has no dynamics bench to vary.
    #[error("--vary-every draws dynamics benches: it needs the dynamic plant")]
    Kinematic,
}

impl Variation {
    /// A variation every `every` seconds of the dynamic plant of `plant`.
    ///
    /// # Errors
    /// A [`VariationError`]: `every` not positive, or the kinematic plant.
    pub fn new(
        every: f64,
        plant: &Plant,
        ranges: BenchRanges,
        seed: u64,
    ) -> Result<Self, VariationError> {
        if !(every.is_finite() && every > 0.0) {
            return Err(VariationError::Every(every));
        }
        match plant {
            Plant::Dynamic(nominal) => Ok(Self {
                every,
                nominal: *nominal,
                ranges,
                seed,
                draws: 0,
            }),
            Plant::Kinematic(_) => Err(VariationError::Kinematic),
        }
    }

    /// The next bench if one is due at `t` s, with its number (from 1).
    ///
    /// # Errors
    /// The ranges make the drawn bench invalid.
    pub fn due(&mut self, t: f64) -> Result<Option<(u64, Bench)>, BenchError> {
        if t < self.every * (self.draws + 1) as f64 {
            return Ok(None);
        }
        self.draws += 1;
        let drawn =
            gait::robust::draw_benches(&self.nominal, &self.ranges, self.seed ^ self.draws, 1)
                .map_err(|(_, e)| e)?;
        Ok(drawn.into_iter().next().map(|b| (self.draws, b)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse() {
        let f = Faults::parse(&["silent=1.5".into(), "stuck-sensor=0".into()]).unwrap();
        assert_eq!(f.silent, Some(1.5));
        assert_eq!(f.stuck_sensor, Some(0.0));
        assert_eq!(f.disconnect, None);
        assert_eq!(
            Faults::parse(&["boom=1".into()]),
            Err(FaultError::Kind("boom".into()))
        );
        assert_eq!(
            Faults::parse(&["silent".into()]),
            Err(FaultError::Form("silent".into()))
        );
        let e = Faults::parse(&["silent=-1".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--fault silent=-1: \"-1\" is not a time in seconds"
        );
        assert!(reached(Some(1.0), 1.0) && !reached(Some(1.0), 0.99) && !reached(None, 9.0));
    }

    #[test]
    fn commands_parse() {
        let parse = |s: &str| s.parse::<Command>().ok();
        assert_eq!(parse(" silent 1.5 "), Some(Command::Silent(1.5)));
        assert_eq!(parse("silent"), None);
        assert_eq!(parse("silent -1"), None);
        assert_eq!(parse("silent 3601"), None);
        assert_eq!(parse("silent 1 2"), None);
        assert_eq!(parse("loud 1"), None);
        assert_eq!(
            parse(" bench benches/damage/weak knee.toml "),
            Some(Command::Bench("benches/damage/weak knee.toml".into()))
        );
        assert_eq!(parse("bench "), None);
        assert_eq!(parse("bench"), None);
    }

    #[test]
    fn the_line_lets_through_what_the_baud_rate_allows() {
        let mut line = LinePace::new(115_200);
        assert_eq!(line.allow(0.0, 1000), 0);
        // 1 ms at 11 520 bytes/s: 11 bytes.
        assert_eq!(line.allow(0.001, 1000), 11);
        line.sent(11);
        assert_eq!(
            line.allow(0.0, 1000),
            0,
            "the remainder is a fraction of a byte"
        );
        // A long idle spell carries over at most 50 ms and 64 bytes.
        assert_eq!(line.allow(10.0, 100_000), 576 + 64);
        assert_eq!(line.allow(0.0, 5), 5, "never more than is queued");
    }

    #[test]
    fn stray_bytes_never_start_a_message_and_follow_the_seed() {
        let mut a = StrayBytes::new(7);
        let bytes: Vec<u8> = (0..4096).map(|_| a.next_byte()).collect();
        assert!(bytes.iter().all(|b| b & 0x80 == 0));
        // Not stuck: xorshift32 from a non-zero state visits many values.
        let distinct: std::collections::BTreeSet<u8> = bytes.iter().copied().collect();
        assert!(distinct.len() > 100, "{}", distinct.len());
        let mut b = StrayBytes::new(7);
        assert!(bytes.iter().all(|&x| x == b.next_byte()));
        let mut c = StrayBytes::new(8);
        assert!(bytes.iter().take(16).any(|&x| x != c.next_byte()));
    }
}
