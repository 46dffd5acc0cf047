//! Provisioning of the ONNX Runtime shared library, and the process's one ORT environment.
//!
//! `ort` is built with `load-dynamic`, so nothing links against ONNX Runtime at build time;
//! at first use we need `libonnxruntime.so.1.32.0` on disk. In order:
//! 1. `ORT_DYLIB_PATH`, when set, is used as is (it must exist; a build other than the
//!    pinned one is accepted with a warning, and `ort` refuses one that is too old);
//! 2. the per-user cache, `$GARVEY_CACHE_DIR` or `$XDG_CACHE_HOME/garvey` or
//!    `~/.cache/garvey`, under `onnxruntime-1.32.0/`, when its sha256 is the pinned one;
//! 3. otherwise the library is fetched from PyPI's `onnxruntime` wheel with
//!    `python3 -m pip download` (the wheel is pinned by version, interpreter tag and
//!    platform so every machine gets the same bytes; `GARVEY_ORT_WHEEL` points at a wheel
//!    already on disk for offline machines), extracted, verified and moved into the cache.
//!
//! A file lock in the cache directory serialises step 3 between processes (parallel test
//! binaries), and the move into place is a rename, so a reader never sees half a file.

use crate::error::OnnxError;
use sha2::{Digest, Sha256};
use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The ONNX Runtime release garvey is pinned to.
pub const ORT_VERSION: &str = "1.32.0";

/// sha256 of `libonnxruntime.so.1.32.0` in PyPI's `onnxruntime-1.32.0` wheel for
/// cp311 / manylinux_2_28_x86_64 (verified December 2026).
pub const ORT_LIB_SHA256: &str = "6c1585d1bbf45b0712ea4a21b705c5fcb4ba04ff2e30f1fbf81a49faf658638f";

/// The file name of the library, inside the wheel (under [`WHEEL_MEMBER_DIR`]) and in the
/// cache.
pub const ORT_LIB_FILE: &str = "libonnxruntime.so.1.32.0";

/// Where the library sits inside the wheel.
pub const WHEEL_MEMBER_DIR: &str = "onnxruntime/capi";

/// The pip arguments that select the pinned wheel, whatever the local Python is.
const PIP_SELECTORS: [&str; 10] = [
    "--python-version",
    "3.11",
    "--implementation",
    "cp",
    "--abi",
    "cp311",
    "--platform",
    "manylinux_2_28_x86_64",
    "--only-binary=:all:",
    "--no-deps",
];

/// How to get one pinned library file: where to cache it, what its checksum must be, and
/// which interpreter runs pip. [`Provisioner::from_env`] is the configuration garvey uses;
/// tests build others.
#[derive(Debug, Clone)]
pub struct Provisioner {
    /// Directory holding the verified library and the lock file.
    pub cache_dir: PathBuf,
    /// Expected sha256 of the library, lower-case hex.
    pub sha256: String,
    /// The library's file name (in the cache and inside the wheel).
    pub lib_file: String,
    /// The Python interpreter that runs `pip download`.
    pub python: String,
    /// The pip requirement, `onnxruntime==1.32.0`.
    pub requirement: String,
    /// A wheel already on disk to extract from instead of downloading.
    pub local_wheel: Option<PathBuf>,
}

impl Provisioner {
    /// The pinned configuration, with the cache directory and interpreter taken from the
    /// environment (`GARVEY_CACHE_DIR`, `XDG_CACHE_HOME`, `HOME`, `GARVEY_PYTHON`,
    /// `GARVEY_ORT_WHEEL`).
    pub fn from_env() -> Result<Self, OnnxError> {
        let base = if let Some(d) = env_path("GARVEY_CACHE_DIR") {
            d
        } else if let Some(d) = env_path("XDG_CACHE_HOME") {
            d.join("garvey")
        } else if let Some(h) = env_path("HOME") {
            h.join(".cache").join("garvey")
        } else {
            return Err(runtime_error(
                "no cache directory: set GARVEY_CACHE_DIR, XDG_CACHE_HOME or HOME, \
                 or point ORT_DYLIB_PATH at libonnxruntime.so",
            ));
        };
        Ok(Self {
            cache_dir: base.join(format!("onnxruntime-{ORT_VERSION}")),
            sha256: ORT_LIB_SHA256.into(),
            lib_file: ORT_LIB_FILE.into(),
            python: std::env::var("GARVEY_PYTHON").unwrap_or_else(|_| "python3".into()),
            requirement: format!("onnxruntime=={ORT_VERSION}"),
            local_wheel: env_path("GARVEY_ORT_WHEEL"),
        })
    }

    /// Path of the library in the cache (it may not exist yet).
    pub fn cached_lib(&self) -> PathBuf {
        self.cache_dir.join(&self.lib_file)
    }

    /// The verified library in the cache, fetching it first if needed.
    pub fn provision(&self) -> Result<PathBuf, OnnxError> {
        let lib = self.cached_lib();
        if self.is_verified(&lib)? {
            return Ok(lib);
        }
        fs::create_dir_all(&self.cache_dir).map_err(|e| OnnxError::io(&self.cache_dir, e))?;
        let lock_path = self.cache_dir.join(".lock");
        let lock = File::create(&lock_path).map_err(|e| OnnxError::io(&lock_path, e))?;
        lock.lock().map_err(|e| OnnxError::io(&lock_path, e))?;
        // Another process may have finished while we waited for the lock.
        let result = if self.is_verified(&lib)? {
            Ok(lib)
        } else {
            self.fetch_locked()
        };
        // Dropping the file releases the lock; unlock explicitly to say so.
        let _ = lock.unlock();
        result
    }

    /// True when `lib` exists and has the pinned checksum. A cache file with another
    /// checksum (a truncated download, a tampered file) is removed so it is fetched again.
    fn is_verified(&self, lib: &Path) -> Result<bool, OnnxError> {
        if !lib.exists() {
            return Ok(false);
        }
        let actual = sha256_file(lib)?;
        if actual == self.sha256 {
            return Ok(true);
        }
        tracing::warn!(
            "{}: sha256 {actual} is not the pinned {}; removing it and fetching again",
            lib.display(),
            self.sha256
        );
        fs::remove_file(lib).map_err(|e| OnnxError::io(lib, e))?;
        Ok(false)
    }

    /// Downloads (or takes the local) wheel and installs the library. Call with the lock held.
    fn fetch_locked(&self) -> Result<PathBuf, OnnxError> {
        if let Some(wheel) = &self.local_wheel {
            return self.install_from_wheel(wheel);
        }
        let download_dir = self
            .cache_dir
            .join(format!("download-{}", std::process::id()));
        let _ = fs::remove_dir_all(&download_dir);
        fs::create_dir_all(&download_dir).map_err(|e| OnnxError::io(&download_dir, e))?;
        tracing::info!(
            "fetching ONNX Runtime {ORT_VERSION} from PyPI into {}",
            self.cache_dir.display()
        );
        let output = Command::new(&self.python)
            .args(["-m", "pip", "download", "--disable-pip-version-check", "-q"])
            .arg(&self.requirement)
            .args(PIP_SELECTORS)
            .arg("-d")
            .arg(&download_dir)
            .output();
        let result = match output {
            Err(e) => Err(runtime_error(format!(
                "cannot run `{} -m pip download {}`: {e}. Install Python 3 with pip, or download \
                 the wheel yourself and set GARVEY_ORT_WHEEL=path/to/wheel, or set \
                 ORT_DYLIB_PATH=path/to/{}",
                self.python, self.requirement, self.lib_file
            ))),
            Ok(out) if !out.status.success() => Err(runtime_error(format!(
                "`{} -m pip download {}` failed ({}): {}. Without network access, download the \
                 wheel elsewhere and set GARVEY_ORT_WHEEL, or set ORT_DYLIB_PATH",
                self.python,
                self.requirement,
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            ))),
            Ok(_) => find_wheel(&download_dir).and_then(|w| self.install_from_wheel(&w)),
        };
        let _ = fs::remove_dir_all(&download_dir);
        result
    }

    /// Extracts the library from a wheel, verifies it and moves it into the cache.
    pub fn install_from_wheel(&self, wheel: &Path) -> Result<PathBuf, OnnxError> {
        fs::create_dir_all(&self.cache_dir).map_err(|e| OnnxError::io(&self.cache_dir, e))?;
        let file = File::open(wheel).map_err(|e| OnnxError::io(wheel, e))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| {
            runtime_error(format!("{}: not a readable wheel: {e}", wheel.display()))
        })?;
        let member = format!("{WHEEL_MEMBER_DIR}/{}", self.lib_file);
        let mut entry = archive.by_name(&member).map_err(|_| {
            runtime_error(format!(
                "{}: has no `{member}`; is it the onnxruntime {ORT_VERSION} wheel?",
                wheel.display()
            ))
        })?;
        let tmp = self
            .cache_dir
            .join(format!(".{}.{}.partial", self.lib_file, std::process::id()));
        let mut hasher = Sha256::new();
        {
            let mut out = File::create(&tmp).map_err(|e| OnnxError::io(&tmp, e))?;
            let mut buf = vec![0u8; 1 << 16];
            loop {
                let n = entry.read(&mut buf).map_err(|e| OnnxError::io(wheel, e))?;
                if n == 0 {
                    break;
                }
                hasher.update(&buf[..n]);
                out.write_all(&buf[..n])
                    .map_err(|e| OnnxError::io(&tmp, e))?;
            }
            out.sync_all().map_err(|e| OnnxError::io(&tmp, e))?;
        }
        let actual = hex(&hasher.finalize());
        if actual != self.sha256 {
            let _ = fs::remove_file(&tmp);
            return Err(OnnxError::Checksum {
                path: wheel.join(&member),
                version: ORT_VERSION,
                expected: self.sha256.clone(),
                actual,
            });
        }
        let lib = self.cached_lib();
        fs::rename(&tmp, &lib).map_err(|e| OnnxError::io(&lib, e))?;
        tracing::info!("ONNX Runtime {ORT_VERSION} installed at {}", lib.display());
        Ok(lib)
    }
}

/// The ONNX Runtime library to load: `ORT_DYLIB_PATH` if set, else the verified cached
/// copy, fetched on first use.
pub fn provision_dylib() -> Result<PathBuf, OnnxError> {
    if let Some(p) = env_path("ORT_DYLIB_PATH") {
        if !p.is_file() {
            return Err(runtime_error(format!(
                "ORT_DYLIB_PATH={} is not a file; unset it to let garvey fetch ONNX Runtime \
                 {ORT_VERSION} itself",
                p.display()
            )));
        }
        return Ok(p);
    }
    if !(cfg!(target_os = "linux") && cfg!(target_arch = "x86_64")) {
        return Err(runtime_error(
            "automatic provisioning covers Linux x86_64 only; install ONNX Runtime \
             1.32 and set ORT_DYLIB_PATH to its shared library",
        ));
    }
    Provisioner::from_env()?.provision()
}

/// The process's ORT environment, created on first call (provisioning the library if
/// needed). ONNX Runtime allows one environment per process; every session shares it.
/// A failure is remembered: later calls return the same message without retrying.
pub fn environment() -> Result<&'static ort::environment::Environment, OnnxError> {
    static ENV: OnceLock<Result<ort::environment::Environment, String>> = OnceLock::new();
    ENV.get_or_init(|| create_environment().map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|m| runtime_error(m.clone()))
}

fn create_environment() -> Result<ort::environment::Environment, OnnxError> {
    let lib = provision_dylib()?;
    if env_path("ORT_DYLIB_PATH").is_some() && sha256_file(&lib)? != ORT_LIB_SHA256 {
        tracing::warn!(
            "ORT_DYLIB_PATH={} is not the pinned ONNX Runtime {ORT_VERSION} build; results may differ",
            lib.display()
        );
    }
    let builder = ort::init_from(&lib).map_err(|e| {
        runtime_error(format!(
            "{e} (set ORT_DYLIB_PATH to a libonnxruntime.so of version {ORT_VERSION}, or unset it)"
        ))
    })?;
    builder
        .with_name("garvey")
        .with_telemetry(false)
        .build()
        .map_err(|e| {
            runtime_error(format!(
                "creating the environment from {}: {e}",
                lib.display()
            ))
        })
}

/// sha256 of a file, lower-case hex.
pub fn sha256_file(path: &Path) -> Result<String, OnnxError> {
    let mut file = File::open(path).map_err(|e| OnnxError::io(path, e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf).map_err(|e| OnnxError::io(path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn find_wheel(dir: &Path) -> Result<PathBuf, OnnxError> {
    let entries = fs::read_dir(dir).map_err(|e| OnnxError::io(dir, e))?;
    entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .ok_or_else(|| runtime_error(format!("pip left no .whl in {}", dir.display())))
}

fn env_path(name: &str) -> Option<PathBuf> {
    std::env::var_os(name)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

fn runtime_error(message: impl Into<String>) -> OnnxError {
    OnnxError::Runtime {
        version: ORT_VERSION,
        message: message.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wheel-shaped zip holding `payload` as the library.
    fn fake_wheel(dir: &Path, payload: &[u8]) -> PathBuf {
        let path = dir.join("onnxruntime-fake.whl");
        let mut zip = zip::ZipWriter::new(File::create(&path).unwrap());
        zip.start_file(
            format!("{WHEEL_MEMBER_DIR}/{ORT_LIB_FILE}"),
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        zip.write_all(payload).unwrap();
        zip.finish().unwrap();
        path
    }

    fn provisioner(dir: &Path, payload: &[u8]) -> Provisioner {
        let mut h = Sha256::new();
        h.update(payload);
        Provisioner {
            cache_dir: dir.join("cache"),
            sha256: hex(&h.finalize()),
            lib_file: ORT_LIB_FILE.into(),
            python: "/nonexistent/python-for-tests".into(),
            requirement: format!("onnxruntime=={ORT_VERSION}"),
            local_wheel: None,
        }
    }

    #[test]
    fn installs_from_a_wheel_verifies_and_caches() {
        let dir = tempfile::tempdir().unwrap();
        let payload = b"not really a shared library";
        let mut p = provisioner(dir.path(), payload);
        p.local_wheel = Some(fake_wheel(dir.path(), payload));
        let lib = p.provision().unwrap();
        assert_eq!(fs::read(&lib).unwrap(), payload);
        // Second call uses the cache: no wheel needed.
        p.local_wheel = None;
        assert_eq!(p.provision().unwrap(), lib);
    }

    #[test]
    fn a_wrong_checksum_is_refused_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let mut p = provisioner(dir.path(), b"the genuine bytes");
        p.local_wheel = Some(fake_wheel(dir.path(), b"tampered bytes"));
        let err = p.provision().unwrap_err().to_string();
        assert!(err.contains("does not match the pinned"), "{err}");
        assert!(!p.cached_lib().exists());
    }

    #[test]
    fn a_corrupt_cache_file_is_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let payload = b"good library";
        let mut p = provisioner(dir.path(), payload);
        fs::create_dir_all(&p.cache_dir).unwrap();
        fs::write(p.cached_lib(), b"truncated").unwrap();
        p.local_wheel = Some(fake_wheel(dir.path(), payload));
        assert_eq!(fs::read(p.provision().unwrap()).unwrap(), payload);
    }

    #[test]
    fn a_missing_python_gives_advice() {
        let dir = tempfile::tempdir().unwrap();
        let p = provisioner(dir.path(), b"x");
        let err = p.provision().unwrap_err().to_string();
        assert!(err.contains("GARVEY_ORT_WHEEL"), "{err}");
        assert!(err.contains("ORT_DYLIB_PATH"), "{err}");
    }

    #[test]
    fn a_wheel_without_the_library_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let wheel = dir.path().join("other.whl");
        let mut zip = zip::ZipWriter::new(File::create(&wheel).unwrap());
        zip.start_file("README", zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.finish().unwrap();
        let mut p = provisioner(dir.path(), b"x");
        p.local_wheel = Some(wheel);
        let err = p.provision().unwrap_err().to_string();
        assert!(err.contains("other.whl") && err.contains("has no"), "{err}");
    }

    #[test]
    fn parallel_provisioning_does_not_race() {
        let dir = tempfile::tempdir().unwrap();
        let payload = vec![7u8; 1 << 20];
        let mut p = provisioner(dir.path(), &payload);
        p.local_wheel = Some(fake_wheel(dir.path(), &payload));
        let handles: Vec<_> = (0..4)
            .map(|_| {
                let p = p.clone();
                std::thread::spawn(move || p.provision().unwrap())
            })
            .collect();
        for h in handles {
            assert_eq!(fs::read(h.join().unwrap()).unwrap(), payload);
        }
    }
}
