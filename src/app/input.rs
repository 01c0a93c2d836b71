//! Input files (`--params`, `--catalogue`, `--profile`): read whole, but only from a regular
//! file and only up to [`MAX_INPUT_BYTES`]. A FIFO blocked the command until a writer came
//! (forever, under `timeout 60`), and `/dev/zero` was read into memory without end (2.5 GB in
//! 5 s); both are refused in one line before anything is read.

use std::io::Read;
use std::path::Path;

/// The largest input file read, bytes: a params file of 300 bores is about 60 kB, a valve
/// catalogue of 1,000 valves about 300 kB, a 100,000-row profile about 2 MB.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The bytes of the regular file at `path` (symlinks followed); otherwise the reason, as the
/// end of a message that names the path ("not a regular file (a FIFO)", "cannot read it: …",
/// "larger than 16 MiB").
pub fn read(path: &Path) -> Result<Vec<u8>, String> {
    // The kind is checked before opening: opening a FIFO for reading blocks until a writer
    // opens it.
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read it: {e}"))?;
    check_kind(&meta)?;
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read it: {e}"))?;
    // The path may have been replaced between the two looks: the open file is checked too.
    check_kind(
        &file
            .metadata()
            .map_err(|e| format!("cannot read it: {e}"))?,
    )?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read it: {e}"))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(format!(
            "larger than {} MiB, the most an input file may hold",
            MAX_INPUT_BYTES >> 20
        ));
    }
    Ok(bytes)
}

/// The same as text: the bytes must be UTF-8.
pub fn read_text(path: &Path) -> Result<String, String> {
    String::from_utf8(read(path)?).map_err(|e| format!("cannot read it: not UTF-8 text ({e})"))
}

/// A regular file, or why not.
fn check_kind(meta: &std::fs::Metadata) -> Result<(), String> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    let kind = if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else {
        "not a file"
    };
    Err(format!("not a regular file ({kind}): give a file"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("pumpgrind-input-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn only_regular_files_are_read_and_only_so_much() {
        let d = scratch("kinds");
        let f = d.join("p.json");
        std::fs::write(&f, b"{}").unwrap();
        assert_eq!(read(&f).unwrap(), b"{}");
        let link = d.join("link.json");
        std::os::unix::fs::symlink(&f, &link).unwrap();
        assert_eq!(read(&link).unwrap(), b"{}");
        assert!(read(&d).unwrap_err().contains("(a directory)"));
        // A FIFO is refused without blocking: nobody ever writes to it.
        let fifo = d.join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            assert!(read(&fifo).unwrap_err().contains("(a FIFO)"));
        }
        if Path::new("/dev/zero").exists() {
            assert!(
                read(Path::new("/dev/zero"))
                    .unwrap_err()
                    .contains("(a character device)")
            );
        }
        // One byte over the bound is refused; the bound itself is read.
        let big = d.join("big.json");
        let file = std::fs::File::create(&big).unwrap();
        file.set_len(MAX_INPUT_BYTES + 1).unwrap();
        assert!(read(&big).unwrap_err().contains("larger than 16 MiB"));
        file.set_len(MAX_INPUT_BYTES).unwrap();
        assert_eq!(read(&big).unwrap().len() as u64, MAX_INPUT_BYTES);
        assert!(
            read(&d.join("missing"))
                .unwrap_err()
                .starts_with("cannot read it: ")
        );
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(read_text(&f).unwrap_err().contains("not UTF-8"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
