//! Output files: every target is checked before any work is done, and written whole or not at
//! all without destroying what is there.
//!
//! A target is a regular file (replaced atomically: written to a temporary file beside it,
//! then renamed over it, keeping its permissions), a new path in a writable folder, or `-` for
//! stdout. A symlink is followed: the file it points to is replaced and the link stays.
//! Anything else — a device, a FIFO, a socket, a folder — is refused, since renaming over it
//! would replace the node itself. Error messages name the path the user gave, never the
//! temporary file.
//!
//! Temporary files and folders are registered in [`TempPath`]: they are removed when the guard
//! drops (on any error) and by a SIGINT/SIGTERM handler, which then exits with 128 + the
//! signal number (130, 143).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard, Once};

use super::{InputError, WriteError};
use ctrlkit::plot::Format;

/// Set once a target is stdout: the command's own text then goes to stderr (see [`stdout_taken`]).
static STDOUT_TAKEN: AtomicBool = AtomicBool::new(false);

/// Whether an output target is stdout: the command's summary must then not be mixed into it.
pub fn stdout_taken() -> bool {
    STDOUT_TAKEN.load(Ordering::SeqCst)
}

/// Where an output goes.
#[derive(Debug, Clone)]
enum Dest {
    /// `-`.
    Stdout,
    /// A regular file or a new path; `real` has every symlink resolved; `id` is the
    /// (device, inode) of an existing file, so two hard links to it are one target.
    File {
        real: PathBuf,
        id: Option<(u64, u64)>,
    },
}

/// One output named on the command line, validated before the computation starts.
#[derive(Debug, Clone)]
pub struct OutputTarget {
    flag: &'static str,
    user: PathBuf,
    dest: Dest,
    /// The image format, for plot targets.
    format: Option<Format>,
}

impl OutputTarget {
    /// A data target (`--csv FILE` or `--csv -`).
    pub fn parse(flag: &'static str, path: &Path) -> Result<Self, InputError> {
        let user = path.to_path_buf();
        let say = |what: String| InputError(format!("{flag} {}: {what}", path.display()));
        if path.as_os_str().is_empty() {
            return Err(InputError(format!(
                "{flag}: the path is empty; give a file, or - for stdout"
            )));
        }
        if path.as_os_str() == "-" {
            STDOUT_TAKEN.store(true, Ordering::SeqCst);
            return Ok(OutputTarget {
                flag,
                user,
                dest: Dest::Stdout,
                format: None,
            });
        }
        if path.as_os_str().to_string_lossy().ends_with('/') {
            return Err(say("names a folder; give a file path".into()));
        }
        let real = resolve(path).map_err(say)?;
        let dir = parent_of(&real);
        probe_dir(&dir).map_err(say)?;
        remove_stale_temps(&real);
        let id = file_id(&real);
        Ok(OutputTarget {
            flag,
            user,
            dest: Dest::File { real, id },
            format: None,
        })
    }

    /// The `--plot` target of a command, when one was given ([`OutputTarget::plot`]).
    pub fn plot_flag(path: Option<&Path>) -> Result<Option<Self>, InputError> {
        path.map(|p| Self::plot("--plot", p)).transpose()
    }

    /// The `--plot` and `--csv` targets of a command that writes both, checked, and refused
    /// when they name the same file or both stdout ([`distinct`]).
    pub fn plot_and_csv(
        plot: Option<&Path>,
        csv: Option<&Path>,
    ) -> Result<(Option<Self>, Option<Self>), InputError> {
        let plot_out = Self::plot_flag(plot)?;
        let csv_out = csv.map(|p| Self::parse("--csv", p)).transpose()?;
        distinct(&[plot_out.as_ref(), csv_out.as_ref()])?;
        Ok((plot_out, csv_out))
    }

    /// A plot target: `.svg` or `.png` by the extension, or `-` for SVG on stdout (PNG is
    /// binary and is only written to a file).
    pub fn plot(flag: &'static str, path: &Path) -> Result<Self, InputError> {
        // What is at the path first (a FIFO named `fifo` is refused as a FIFO), then the format.
        let mut t = Self::parse(flag, path)?;
        let format = if path.as_os_str() == "-" {
            Format::Svg
        } else {
            Format::from_path(path).map_err(|_| {
                InputError(format!(
                    "{flag} {}: the extension tells the image format: use .svg or .png (or - for SVG on stdout)",
                    path.display()
                ))
            })?
        };
        t.format = Some(format);
        Ok(t)
    }

    /// The image format of a plot target (SVG for anything else).
    pub fn format(&self) -> Format {
        self.format.unwrap_or(Format::Svg)
    }

    /// Whether the target is stdout.
    pub fn is_stdout(&self) -> bool {
        matches!(self.dest, Dest::Stdout)
    }

    /// Whether two targets are the same file: stdout twice, the same canonical path, or
    /// (for existing files) the same (device, inode), which also catches hard links.
    fn same_as(&self, other: &OutputTarget) -> bool {
        match (&self.dest, &other.dest) {
            (Dest::Stdout, Dest::Stdout) => true,
            (Dest::File { real: a, id: ia }, Dest::File { real: b, id: ib }) => {
                a == b || (ia.is_some() && ia == ib)
            }
            _ => false,
        }
    }

    /// Write `bytes` whole: to stdout, or atomically into the file. The target was accepted
    /// before the work, so a failure here is a failed write ([`WriteError`], exit 1).
    pub fn write(&self, bytes: &[u8]) -> anyhow::Result<()> {
        let say =
            |what: String| WriteError(format!("{} {}: {what}", self.flag, self.user.display()));
        match &self.dest {
            Dest::Stdout => {
                let mut out = std::io::stdout().lock();
                out.write_all(bytes)
                    .and_then(|()| out.flush())
                    .map_err(|e| say(format!("cannot write to stdout: {e}")))?;
                Ok(())
            }
            Dest::File { real, .. } => write_atomic(real, bytes).map_err(|e| say(e).into()),
        }
    }
}

/// Refuse two targets that name the same file (under any spelling), or stdout twice.
pub fn distinct(targets: &[Option<&OutputTarget>]) -> Result<(), InputError> {
    let list: Vec<&OutputTarget> = targets.iter().flatten().copied().collect();
    for (i, a) in list.iter().enumerate() {
        for b in &list[..i] {
            if a.same_as(b) {
                return Err(InputError(format!(
                    "{} {} and {} {} name the same {}: give two different targets",
                    b.flag,
                    b.user.display(),
                    a.flag,
                    a.user.display(),
                    if a.is_stdout() { "stream" } else { "file" }
                )));
            }
        }
    }
    Ok(())
}

/// The (device, inode) of an existing file; `None` for a new path (or off Unix, where the
/// canonical path alone identifies a target).
fn file_id(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// The folder a path lives in (`.` for a bare name).
pub fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What a file type is, for messages.
fn kind_name(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// The file a target path writes: an existing regular file (symlinks resolved) or a new path
/// (a dangling symlink's final target). Anything else is refused.
fn resolve(path: &Path) -> Result<PathBuf, String> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => {
            if m.permissions().readonly() {
                return Err("the file is read-only; it is not replaced".into());
            }
            std::fs::canonicalize(path).map_err(|e| format!("cannot resolve the path: {e}"))
        }
        Ok(m) => Err(format!(
            "is {}, not a regular file; give a file path, or - for stdout",
            kind_name(m.file_type())
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A new path, perhaps behind a dangling symlink: follow the links by hand.
            let mut p = path.to_path_buf();
            for _ in 0..40 {
                match std::fs::symlink_metadata(&p) {
                    Ok(m) if m.file_type().is_symlink() => {
                        let t = std::fs::read_link(&p)
                            .map_err(|e| format!("cannot read the link: {e}"))?;
                        p = if t.is_absolute() {
                            t
                        } else {
                            parent_of(&p).join(t)
                        };
                    }
                    Ok(_) => return Err("changed while it was examined".into()),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                        let dir = parent_of(&p);
                        let Some(name) = p.file_name() else {
                            return Err("names a folder; give a file path".into());
                        };
                        let dir = match std::fs::metadata(&dir) {
                            Ok(m) if m.is_dir() => std::fs::canonicalize(&dir)
                                .map_err(|e| format!("cannot resolve the path: {e}"))?,
                            Ok(_) => {
                                return Err(format!("{} is not a folder", dir.display()));
                            }
                            Err(_) => {
                                return Err(format!("the folder {} does not exist", dir.display()));
                            }
                        };
                        return Ok(dir.join(name));
                    }
                    Err(e) => return Err(format!("cannot examine the path: {e}")),
                }
            }
            Err("too many levels of symbolic links".into())
        }
        Err(e) => Err(format!("cannot examine the path: {e}")),
    }
}

/// The temporary name beside `target` for process `pid`.
fn temp_name(target: &Path, pid: u32) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "output".into());
    parent_of(target).join(format!(".{name}.{pid}.tmp"))
}

/// The temporary name beside `target`.
fn temp_beside(target: &Path) -> PathBuf {
    temp_name(target, std::process::id())
}

/// Whether process `pid` is alive (Linux: /proc; elsewhere it is assumed alive, so nothing
/// of another process is ever removed).
pub fn pid_alive(pid: u32) -> bool {
    !Path::new("/proc/self").exists() || Path::new("/proc").join(pid.to_string()).exists()
}

/// Remove the temporary files a crashed run left beside `real` (their process is gone).
fn remove_stale_temps(real: &Path) {
    let Some(name) = real.file_name().map(|n| n.to_string_lossy().to_string()) else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(parent_of(real)) else {
        return;
    };
    let prefix = format!(".{name}.");
    for e in entries.flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        if let Some(pid) = n.strip_prefix(&prefix).and_then(|r| r.strip_suffix(".tmp"))
            && let Ok(pid) = pid.parse::<u32>()
            && pid != std::process::id()
            && !pid_alive(pid)
            && e.file_type().is_ok_and(|t| t.is_file())
            && e.path() == temp_name(real, pid)
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Check that files can be created in `dir`, and removed again, by creating (and removing)
/// one: permission bits do not tell (root, read-only mounts, /proc). A folder that lets files
/// be created but not removed or renamed (append-only, `chattr +a`) is refused too: the
/// atomic write's rename over the target would fail after the work, leaving its temporary
/// file (the probe's empty file is all that folder keeps).
pub fn probe_dir(dir: &Path) -> Result<(), String> {
    let probe = dir.join(format!(".pumpgrind-probe.{}.tmp", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => std::fs::remove_file(&probe).map_err(|e| {
            format!(
                "cannot replace files in {} (files can be created there but not removed: {e}; is it append-only?)",
                dir.display()
            )
        }),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(format!("cannot create files in {}: {e}", dir.display())),
    }
}

/// Write `bytes` into `real` (a resolved target) through a temporary file renamed over it.
fn write_atomic(real: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = TempPath::new(temp_beside(real));
    let old_perm = std::fs::metadata(real).ok().map(|m| m.permissions());
    let mut f = std::fs::File::create(tmp.path()).map_err(|e| format!("cannot create: {e}"))?;
    f.write_all(bytes)
        .map_err(|e| format!("cannot write: {e}"))?;
    f.sync_all().map_err(|e| format!("cannot write: {e}"))?;
    drop(f);
    if let Some(p) = old_perm {
        let _ = std::fs::set_permissions(tmp.path(), p);
    }
    // The target was checked before the work; check again that it is still a file (or
    // absent) right before the rename, which would replace any node.
    let _lock = critical();
    match std::fs::symlink_metadata(real) {
        Ok(m) if m.is_file() => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Ok(m) => {
            return Err(format!(
                "became {} during the run; not replaced",
                kind_name(m.file_type())
            ));
        }
        Err(e) => return Err(format!("cannot examine the path: {e}")),
    }
    std::fs::rename(tmp.path(), real).map_err(|e| format!("cannot replace the file: {e}"))?;
    Ok(())
}

/// Temporary paths to remove on a signal.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static HANDLER: Once = Once::new();

fn temps() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Hold while creating, filling or renaming temporary paths: the signal handler waits for it,
/// so it never removes a folder that is being moved into place, and once it has run no
/// further file is written.
pub fn critical() -> MutexGuard<'static, Vec<PathBuf>> {
    temps()
}

/// Remove a temporary file or folder, whichever it is.
fn remove(p: &Path) {
    match std::fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => {
            // Retry: a file may appear while the folder is being removed.
            for _ in 0..3 {
                if std::fs::remove_dir_all(p).is_ok() {
                    break;
                }
            }
        }
        Ok(_) => {
            let _ = std::fs::remove_file(p);
        }
        Err(_) => {}
    }
}

/// Install the SIGINT/SIGTERM handler once: remove every registered temporary path, then exit
/// with 128 + the signal number.
fn install_handler() {
    HANDLER.call_once(|| {
        #[cfg(unix)]
        {
            use signal_hook::consts::{SIGINT, SIGTERM};
            if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
                std::thread::spawn(move || {
                    if let Some(sig) = signals.forever().next() {
                        let list = temps();
                        for p in list.iter() {
                            remove(p);
                        }
                        // Exit while holding the lock: the main thread writes nothing more.
                        std::process::exit(128 + sig);
                    }
                });
            }
        }
    });
}

/// A temporary file or folder that is removed when the guard drops (unless it was moved
/// away) and by the signal handler.
#[derive(Debug)]
pub struct TempPath(PathBuf);

impl TempPath {
    /// Register `path` (not yet created) for removal.
    pub fn new(path: PathBuf) -> Self {
        install_handler();
        temps().push(path.clone());
        TempPath(path)
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        let mut list = temps();
        remove(&self.0);
        if let Some(i) = list.iter().position(|p| p == &self.0) {
            list.remove(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pumpgrind-out-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn symlink_target_is_written_through_and_the_link_stays() {
        let d = scratch("link");
        let file = d.join("real.csv");
        std::fs::write(&file, "old").unwrap();
        let link = d.join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        let t = OutputTarget::parse("--csv", &link).unwrap();
        t.write(b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        // A dangling link: its target is created.
        let dangling = d.join("dangling.csv");
        std::os::unix::fs::symlink("sub/../made.csv", &dangling).unwrap();
        std::fs::create_dir(d.join("sub")).unwrap();
        OutputTarget::parse("--csv", &dangling)
            .unwrap()
            .write(b"x")
            .unwrap();
        assert_eq!(std::fs::read(d.join("made.csv")).unwrap(), b"x");
        assert!(
            std::fs::symlink_metadata(&dangling)
                .unwrap()
                .file_type()
                .is_symlink()
        );
    }

    #[test]
    fn replacing_a_file_keeps_its_permissions_and_leaves_no_temp() {
        use std::os::unix::fs::PermissionsExt as _;
        let d = scratch("perm");
        let file = d.join("a.csv");
        std::fs::write(&file, "old").unwrap();
        std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o640)).unwrap();
        OutputTarget::parse("--csv", &file)
            .unwrap()
            .write(b"new")
            .unwrap();
        let m = std::fs::metadata(&file).unwrap();
        assert_eq!(m.permissions().mode() & 0o777, 0o640);
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    /// A crash during a write left `.NAME.PID.tmp` beside the target: the next run removes it
    /// (and leaves a live process's alone).
    #[test]
    fn a_stale_temp_file_of_a_crashed_run_is_removed() {
        let d = scratch("stale");
        let file = d.join("a.csv");
        let stale = d.join(".a.csv.2000000000.tmp");
        std::fs::write(&stale, "partial").unwrap();
        let live = d.join(format!(".a.csv.{}.tmp", std::process::id()));
        let parent = d.join(".a.csv.1.tmp"); // pid 1 is alive
        std::fs::write(&parent, "theirs").unwrap();
        OutputTarget::parse("--csv", &file)
            .unwrap()
            .write(b"x")
            .unwrap();
        assert!(!stale.exists() && !live.exists() && parent.exists());
        assert_eq!(std::fs::read(&file).unwrap(), b"x");
    }

    #[test]
    fn same_file_under_two_spellings_is_refused() {
        let d = scratch("same");
        std::fs::create_dir(d.join("sub")).unwrap();
        let a = OutputTarget::parse("--plot", &d.join("x.svg")).unwrap();
        let b = OutputTarget::parse("--csv", &d.join("sub/../x.svg")).unwrap();
        let e = distinct(&[Some(&a), Some(&b)]).unwrap_err().0;
        assert!(e.contains("same file"), "{e}");
        let c = OutputTarget::parse("--csv", &d.join("y.csv")).unwrap();
        distinct(&[Some(&a), Some(&c), None]).unwrap();
    }

    #[test]
    fn devices_fifos_sockets_and_folders_are_refused() {
        let d = scratch("nodes");
        let fifo = d.join("fifo");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let sock = d.join("sock");
        let _l = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        for (p, what) in [
            (PathBuf::from("/dev/null"), "character device"),
            (fifo, "FIFO"),
            (sock, "socket"),
            (d.clone(), "folder"),
        ] {
            let e = OutputTarget::parse("--csv", &p).unwrap_err().0;
            assert!(
                e.contains(what) && e.contains(&p.display().to_string()),
                "{e}"
            );
        }
    }
}
