//! Keeping a domain's node registry out of other users' reach.
//!
//! iceoryx2 0.10 creates every file of a domain for its owner alone, except
//! one: the global management segment (`/dev/shm/{prefix}…_node.{version}.global_mgmt`,
//! a counter every new node increments), which it makes readable and
//! writable by all. Any local user could then overwrite it, and no client
//! could create its node any more (`UnableToGenerateUniqueNodeId`): not even
//! root's `visroad halt`. The daemon calls [`keep_registry_private`] once
//! its node exists; clients run as the daemon's user (iceoryx2 0.10 lets
//! only one user use a domain), so they are not affected.

use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

use crate::IpcError;

/// Where POSIX shared memory lives on Linux (`shm_open(3)`).
const SHM_DIR: &str = "/dev/shm";
/// The file-name suffix of iceoryx2's global management segment.
const SUFFIX: &str = ".global_mgmt";

/// Makes the global management segment of domain `prefix` readable and
/// writable by this process's user only. Refuses, naming the file, one that
/// another user owns (created before the daemon to share it, or to block
/// it) or that is not a plain file; the daemon then exits instead of
/// serving a domain that user can break.
pub fn keep_registry_private(prefix: &str) -> Result<Vec<PathBuf>, IpcError> {
    keep_private_in(Path::new(SHM_DIR), prefix, euid())
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// Whether `name` is the registry of domain `prefix` exactly:
/// `{prefix}{40 hex digits}_node.{version}.global_mgmt`, so that domain
/// `visroad_` leaves `visroad_dry_`'s alone.
fn is_registry(name: &str, prefix: &str) -> bool {
    let Some((hash, tail)) = name
        .strip_prefix(prefix)
        .and_then(|rest| rest.split_at_checked(40))
    else {
        return false;
    };
    hash.bytes().all(|b| b.is_ascii_hexdigit())
        && tail.starts_with("_node.")
        && tail.ends_with(SUFFIX)
}

fn keep_private_in(dir: &Path, prefix: &str, uid: u32) -> Result<Vec<PathBuf>, IpcError> {
    let refuse = |path: &Path, why: String| IpcError {
        context: format!("securing {}", path.display()),
        message: why,
        advice: Some(
            "another user can write this IPC domain's node registry: stop every visroad process of the domain, remove the file and start the daemon again (docs/security.md)",
        ),
    };
    let entries = std::fs::read_dir(dir)
        .map_err(|e| IpcError::new(format!("listing {}", dir.display()), e))?;
    let mut secured = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        if !name.to_str().is_some_and(|n| is_registry(n, prefix)) {
            continue;
        }
        let path = entry.path();
        // lstat: a link planted in the domain's name is refused, not followed.
        let meta = std::fs::symlink_metadata(&path)
            .map_err(|e| IpcError::new(format!("inspecting {}", path.display()), e))?;
        if !meta.file_type().is_file() {
            return Err(refuse(&path, "not a plain file".into()));
        }
        if meta.uid() != uid {
            return Err(refuse(
                &path,
                format!(
                    "owned by uid {}, not by this daemon's uid {uid}",
                    meta.uid()
                ),
            ));
        }
        let file = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&path)
            .map_err(|e| IpcError::new(format!("opening {}", path.display()), e))?;
        file.set_permissions(std::fs::Permissions::from_mode(0o600))
            .map_err(|e| IpcError::new(format!("making {} private", path.display()), e))?;
        secured.push(path);
    }
    Ok(secured)
}
