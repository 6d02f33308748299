//! What every bridge shares: the frame sent each step, the reply, a stack process the
//! bridge started, and waiting for an answer with a deadline (never a hang).

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::pilot::Sticks;

/// The vehicle as the stacks see it (NED world, FRD body), at `time`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Frame {
    /// The sample's time (s).
    pub time: f64,
    /// The communication step that follows (s).
    pub step: f64,
    /// Body rates (rad/s, FRD).
    pub gyro: [f64; 3],
    /// Specific force (m/s², FRD; level at rest (0, 0, −g)).
    pub accel: [f64; 3],
    /// Attitude, FRD body to NED, (w, x, y, z).
    pub quaternion: [f64; 4],
    pub velocity: [f64; 3],
    pub position: [f64; 3],
    /// Static pressure (Pa).
    pub pressure: f64,
    /// Magnetic field (gauss, FRD).
    pub mag: [f64; 3],
    /// A GPS fix: latitude, longitude (deg), altitude (m above the ellipsoid).
    pub geodetic: [f64; 3],
    /// The GPS fix's NED velocity (m/s).
    pub gps_velocity: [f64; 3],
    /// Whether a new GPS fix, barometer or magnetometer sample is in this frame.
    pub new_gps: bool,
    pub new_baro: bool,
    pub new_mag: bool,
    /// The RC channels (µs) for a stack that takes sticks (Betaflight).
    pub sticks: Sticks,
}

/// What the stack answered.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reply {
    /// Motor outputs in [0, 1], the stack's own order.
    pub outputs: [f64; 4],
    pub armed: bool,
}

/// A bridge to one stack.
pub trait Bridge: Send {
    /// Sends `frame` and returns what the stack commands for the step that follows.
    fn exchange(&mut self, frame: &Frame) -> Result<Reply, String>;
}

/// A stack the bridge started (a SITL binary), in a working directory of its own; killed
/// when dropped.
pub struct Process {
    pub name: String,
    child: Child,
    log: PathBuf,
    /// Why the system could not say whether the child runs, when it once could not (wine
    /// sometimes answers "Invalid handle" for the Linux SITL a Windows DLL started).
    unasked: Option<String>,
    // Removed after the child is gone (declared after it).
    _dir: WorkDir,
}

/// A fresh directory under the system's temporary one, removed when dropped.
///
/// Not the `tempfile` crate: its random names come from a thread-local generator whose
/// seed takes `thread::current()`, which leaves a thread-exit destructor in this library;
/// a host that unloads the FMU while that thread lives on (OMSimulator does) then crashes
/// when the thread ends (the FMUs link against glibc 2.17, which cannot keep the library
/// loaded for it).
struct WorkDir(PathBuf);

impl WorkDir {
    fn new(prefix: &str) -> io::Result<WorkDir> {
        use std::sync::atomic::{AtomicU32, Ordering};
        static COUNT: AtomicU32 = AtomicU32::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        loop {
            let n = COUNT.fetch_add(1, Ordering::Relaxed);
            let dir =
                std::env::temp_dir().join(format!("{prefix}{}-{n}-{nanos}", std::process::id()));
            match fs::create_dir(&dir) {
                Ok(()) => return Ok(WorkDir(dir)),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

impl Process {
    /// Starts `program` with `args` and `env` in a fresh directory holding `files`
    /// (source, name there); its output goes to a log whose end errors quote.
    pub fn start(
        name: &str,
        program: &Path,
        args: &[String],
        env: &[(String, String)],
        files: &[(PathBuf, &str)],
    ) -> Result<Process, String> {
        let dir = WorkDir::new("quadfmu-flight-stack-")
            .map_err(|e| format!("cannot make a working directory for {name}: {e}"))?;
        for (source, there) in files {
            fs::copy(source, dir.path().join(there))
                .map_err(|e| format!("cannot copy {} for {name}: {e}", source.display()))?;
        }
        let log = dir.path().join("stack.log");
        let out =
            fs::File::create(&log).map_err(|e| format!("cannot open {}: {e}", log.display()))?;
        let err = out.try_clone().map_err(|e| e.to_string())?;
        let mut command = Command::new(program);
        command
            .args(args)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .current_dir(dir.path())
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err);
        die_with_parent(&mut command);
        let child = command
            .spawn()
            .map_err(|e| format!("cannot start {name} ({}): {e}", program.display()))?;
        Ok(Process {
            name: name.to_string(),
            child,
            log,
            unasked: None,
            _dir: dir,
        })
    }

    /// Ok while it runs (or while the system cannot say: then the wait's own deadline
    /// decides, and its error says the process could not be asked); else why it stopped,
    /// with the end of its output.
    pub fn alive(&mut self) -> Result<(), String> {
        let polled = self.child.try_wait();
        self.judge(polled)
    }

    fn judge(&mut self, polled: io::Result<Option<ExitStatus>>) -> Result<(), String> {
        match polled {
            Ok(None) => Ok(()),
            Ok(Some(status)) => Err(format!(
                "{} (pid {}) stopped ({status}); the end of its output:\n{}",
                self.name,
                self.child.id(),
                self.tail()
            )),
            Err(e) => {
                self.unasked = Some(format!(
                    "the system could not say whether {} (pid {}) still runs: {e}",
                    self.name,
                    self.child.id()
                ));
                Ok(())
            }
        }
    }

    /// The last lines it printed.
    pub fn tail(&self) -> String {
        let text = fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(12)..].join("\n")
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A stack in lockstep waits for its next packet forever: if the master is killed (no
/// destructor runs), the kernel stops the stack with it (Linux: the parent-death signal).
#[cfg(target_os = "linux")]
fn die_with_parent(command: &mut Command) {
    use std::os::unix::process::CommandExt;
    // SAFETY: the closure runs in the forked child before exec and calls only prctl, which
    // is async-signal-safe; it touches no memory of the parent.
    unsafe {
        command.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) == -1 {
                return Err(io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

#[cfg(not(target_os = "linux"))]
fn die_with_parent(_command: &mut Command) {}

/// How often a wait looks at the stack process and the deadline.
pub const POLL: Duration = Duration::from_millis(20);

/// Calls `attempt` (which waits at most [`POLL`] itself) until it gives a value, the
/// `process` stops, or `timeout` passes; `what` names what is awaited in the error.
pub fn wait_for<T>(
    timeout: Duration,
    mut process: Option<&mut Process>,
    what: &dyn Fn() -> String,
    mut attempt: impl FnMut() -> io::Result<Option<T>>,
) -> Result<T, String> {
    let start = Instant::now();
    loop {
        if let Some(value) = attempt().map_err(|e| format!("{}: {e}", what()))? {
            return Ok(value);
        }
        if let Some(p) = process.as_deref_mut() {
            p.alive().map_err(|e| format!("{}: {e}", what()))?;
        }
        if start.elapsed() >= timeout {
            let unasked = process
                .and_then(|p| p.unasked.as_ref())
                .map_or(String::new(), |why| format!(" ({why})"));
            return Err(format!(
                "{} did not come within the timeout ({:.3} s): is the stack running and \
                 pointed at this address?{unasked}",
                what(),
                timeout.as_secs_f64()
            ));
        }
    }
}

/// Whether an I/O error is a read timeout (the platforms differ in its kind).
pub fn timed_out(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// `HOST:PORT` of an address like `udp:HOST:PORT` or `HOST:PORT`, the scheme checked.
pub fn host_port(address: &str, scheme: &str, default: &str) -> Result<(String, u16), String> {
    let text = if address.trim().is_empty() {
        default
    } else {
        address.trim()
    };
    let rest = text.strip_prefix(&format!("{scheme}:")).unwrap_or(text);
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| format!("address \"{text}\": expected {scheme}:HOST:PORT"))?;
    let port = port
        .parse::<u16>()
        .map_err(|_| format!("address \"{text}\": the port \"{port}\" is not a number 0–65535"))?;
    Ok((host.to_string(), port))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_parse_with_or_without_their_scheme() {
        assert_eq!(
            host_port("", "udp", "udp:127.0.0.1:9002").unwrap(),
            ("127.0.0.1".into(), 9002)
        );
        assert_eq!(
            host_port("tcp:0.0.0.0:4561", "tcp", "").unwrap(),
            ("0.0.0.0".into(), 4561)
        );
        assert_eq!(
            host_port("localhost:9000", "udp", "").unwrap(),
            ("localhost".into(), 9000)
        );
        assert!(
            host_port("127.0.0.1", "udp", "")
                .unwrap_err()
                .contains("HOST:PORT")
        );
        assert!(
            host_port("h:99999", "udp", "")
                .unwrap_err()
                .contains("not a number")
        );
    }

    #[test]
    fn a_wait_ends_at_its_deadline_or_when_the_process_stops() {
        let what = || "the answer".to_string();
        let err = wait_for::<()>(Duration::from_millis(50), None, &what, || {
            std::thread::sleep(POLL);
            Ok(None)
        })
        .unwrap_err();
        assert!(err.contains("did not come within the timeout"), "{err}");

        let mut p = Process::start(
            "a stack",
            Path::new("sh"),
            &["-c".into(), "echo going; exit 3".into()],
            &[],
            &[],
        )
        .unwrap();
        let err = wait_for::<()>(Duration::from_secs(3600), Some(&mut p), &what, || {
            std::thread::sleep(POLL);
            Ok(None)
        })
        .unwrap_err();
        assert!(err.contains("stopped") && err.contains("going"), "{err}");
    }

    /// CI once failed: under wine, asking whether the Linux SITL a Windows DLL started
    /// still ran gave "Invalid handle" while it ran, and the step failed. Not knowing is
    /// not a stop: the wait goes on to its deadline and then says why it could not ask.
    #[test]
    fn a_process_the_system_cannot_ask_about_is_waited_for_until_the_deadline() {
        let mut p =
            Process::start("a stack", Path::new("sleep"), &["30".into()], &[], &[]).unwrap();
        let invalid = io::Error::other("Invalid handle. (os error 6)");
        assert_eq!(p.judge(Err(invalid)), Ok(()));
        let what = || "the answer".to_string();
        let err = wait_for::<()>(Duration::from_millis(50), Some(&mut p), &what, || {
            std::thread::sleep(POLL);
            Ok(None)
        })
        .unwrap_err();
        assert!(
            err.contains("did not come within the timeout")
                && err.contains("could not say whether a stack")
                && err.contains("Invalid handle"),
            "{err}"
        );
    }
}
