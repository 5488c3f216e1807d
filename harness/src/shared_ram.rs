//! The board's RAM as a file the host maps: QEMU's `memory-backend-file,share=on` backs the
//! emulated board's PSRAM with it, so the host and the board see the same bytes, without
//! copies. It lives in `/dev/shm` (memory, never written back to a disk) where there is one,
//! else in the temporary folder, and is unlinked as soon as QEMU has it open, so that nothing
//! is left behind even if this process is killed.

use std::cell::Cell;
use std::fs::{File, OpenOptions};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use wire::mailbox::Mailbox;

/// The board's PSRAM, bytes (QEMU's mps2-an386 has 16 MiB).
pub const SIZE: usize = 16 << 20;

/// A file mapped shared into this process.
pub struct SharedRam {
    base: *mut libc::c_void,
    path: PathBuf,
    /// Whether the file still has its name.
    linked: Cell<bool>,
    _file: File,
}

impl SharedRam {
    /// Creates a fresh all-zero file of [`SIZE`] bytes, named after `tag`, and maps it.
    pub fn create(tag: &str) -> std::io::Result<Self> {
        let dir = Path::new("/dev/shm");
        let dir = if dir.is_dir() {
            dir.to_path_buf()
        } else {
            std::env::temp_dir()
        };
        let path = dir.join(format!("cyberoctopus-{tag}.ram"));
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)?;
        file.set_len(SIZE as u64)?;
        // SAFETY: a fresh shared mapping of the whole file, which is SIZE bytes long; the
        // result is checked.
        #[allow(unsafe_code)]
        let base = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                SIZE,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                file.as_raw_fd(),
                0,
            )
        };
        if base == libc::MAP_FAILED {
            let error = std::io::Error::last_os_error();
            let _ = std::fs::remove_file(&path);
            return Err(error);
        }
        Ok(Self {
            base,
            path,
            linked: Cell::new(true),
            _file: file,
        })
    }

    /// The file's path (gone after [`SharedRam::unlink`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Removes the file's name; the mappings stay.
    pub fn unlink(&self) {
        if self.linked.replace(false) {
            let _ = std::fs::remove_file(&self.path);
        }
    }

    /// The mailbox of a board of `N` elements at the region's start.
    pub fn mailbox<const N: usize>(&self) -> &Mailbox<N> {
        const { assert!(std::mem::size_of::<Mailbox<N>>() <= SIZE) };
        // SAFETY: the mapping is page-aligned, SIZE bytes long and lives as long as `self`; an
        // all-zero region is a valid mailbox (plain numbers and atomics only), and every
        // access goes through its atomics and seqlocks, whoever writes on the other side.
        #[allow(unsafe_code)]
        unsafe {
            &*self.base.cast::<Mailbox<N>>()
        }
    }
}

impl Drop for SharedRam {
    fn drop(&mut self) {
        // SAFETY: `base` is this object's mapping of SIZE bytes, and no reference into it
        // outlives `self` (`mailbox` borrows `self`).
        #[allow(unsafe_code)]
        unsafe {
            libc::munmap(self.base, SIZE);
        }
        self.unlink();
    }
}
