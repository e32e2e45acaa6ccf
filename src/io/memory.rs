//! The memory budget: what a frame will need before it is decoded, the default budget the
//! machine allows, and a gate that keeps the frames in flight within it.
//!
//! A frame whose estimate exceeds the budget fails alone, before anything is allocated
//! (see [`crate::io::frame::read_header`]). Frames that fit wait at the gate until the
//! frames already in flight leave room, so the budget holds for any thread count and the
//! output does not depend on it.

use crate::cut::blocks::BLOCK;
use crate::cut::moments::LINE;
use std::sync::Mutex;

/// Bytes per pixel of the cut's tables: the coarse summed-area tables ([`crate::cut::sat`])
/// of f64 energy and u32 count, each two entries per [`BLOCK`] pixels, the light
/// placement's seven f64 sums per block ([`crate::cut::blocks::PlacementBlocks`]), and the
/// variance split's moment lines, two kinds of line of two f64 every `LINE` pixels
/// (`crate::cut::moments`): 2.22, rounded up.
pub const TABLE_BYTES_PER_PIXEL: u64 = (2 * (8 + 4) * BLOCK as u64 * LINE as u64
    + 7 * 8 * LINE as u64
    + 2 * 2 * 8 * (BLOCK * BLOCK) as u64)
    .div_ceil((BLOCK * BLOCK * LINE) as u64);
/// Bytes per pixel of a decoded RGB f32 frame.
pub const FRAME_BYTES_PER_PIXEL: u64 = 12;

/// The default budget: three quarters of the physical memory, or of the process's address
/// space or data limit (`ulimit -v`, `ulimit -d`) when one is lower. The quarter left is for
/// the program, its threads and the allocator's slack.
#[must_use]
pub fn default_budget() -> u64 {
    let mut least = physical_memory().unwrap_or(8 << 30);
    for limit in process_limits().into_iter().flatten() {
        least = least.min(limit);
    }
    least / 4 * 3
}

/// Under an address-space or data limit (`ulimit -v`, `ulimit -d`), has glibc's allocator
/// keep one arena for every thread: each further arena reserves 64 MiB of address space
/// that no budget sees, which four threads' arenas took from a 342 MiB limit until a 96 MiB
/// frame could not be allocated even alone. probecut allocates few, large blocks (frames,
/// tables), so one arena costs it nothing measurable. Without a limit, or off glibc, it does
/// nothing. Returns whether it did. Call it before the threads start (the command line does).
pub fn fit_allocator_to_limits() -> bool {
    if process_limits().iter().all(Option::is_none) {
        return false;
    }
    one_arena()
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn one_arena() -> bool {
    // SAFETY: mallopt takes two integers and changes only the allocator's own settings.
    unsafe { libc::mallopt(libc::M_ARENA_MAX, 1) == 1 }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn one_arena() -> bool {
    false
}

#[cfg(unix)]
fn physical_memory() -> Option<u64> {
    // SAFETY: sysconf takes no pointers and only reads configuration.
    let pages = unsafe { libc::sysconf(libc::_SC_PHYS_PAGES) };
    let pages = u64::try_from(pages).ok().filter(|&p| p > 0)?;
    Some(pages * page_size()? as u64)
}

/// The system's page size in bytes.
#[cfg(unix)]
fn page_size() -> Option<usize> {
    // SAFETY: sysconf takes no pointers and only reads configuration.
    let size = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    usize::try_from(size).ok().filter(|&s| s > 0)
}

#[cfg(not(unix))]
fn physical_memory() -> Option<u64> {
    None
}

#[cfg(unix)]
fn process_limits() -> [Option<u64>; 2] {
    let get = |resource| {
        let mut limit = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes only the struct it is given.
        let ok = unsafe { libc::getrlimit(resource, &mut limit) } == 0;
        // rlim_t is u64 on Linux and macOS, but not by definition.
        #[allow(clippy::unnecessary_cast)]
        (ok && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur as u64)
    };
    [get(libc::RLIMIT_AS), get(libc::RLIMIT_DATA)]
}

#[cfg(not(unix))]
fn process_limits() -> [Option<u64>; 2] {
    [None, None]
}

/// Asks the kernel to back the whole pages of `len` bytes at `start` (memory this process
/// has allocated and not yet written) with huge pages where it can: a frame's memory is
/// then faulted in a few hundred times instead of once per 4 KiB page. Advice only: the
/// contents and the result do not change, and a refusal is ignored.
#[cfg(target_os = "linux")]
pub(crate) fn advise_huge_pages(start: *mut u8, len: usize) {
    let Some(page) = page_size() else {
        return;
    };
    let first = (start as usize).div_ceil(page) * page;
    let end = (start as usize).saturating_add(len) / page * page;
    if end > first {
        // SAFETY: [first, end) lies within the caller's allocation, and MADV_HUGEPAGE only
        // changes how its pages are backed, never what they hold.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

/// Huge pages are a Linux advice; elsewhere there is nothing to do.
#[cfg(not(target_os = "linux"))]
pub(crate) fn advise_huge_pages(_start: *mut u8, _len: usize) {}

/// Bytes as the messages print them: bytes below 1 KiB, KiB below 1 MiB, MiB below 10 GiB,
/// else GiB.
#[must_use]
pub fn human(bytes: u64) -> String {
    const MIB: f64 = (1u64 << 20) as f64;
    if bytes < 1 << 10 {
        format!("{bytes} byte{}", if bytes == 1 { "" } else { "s" })
    } else if bytes < 1 << 20 {
        format!("{:.0} KiB", bytes as f64 / 1024.0)
    } else if bytes < 10 << 30 {
        format!("{:.0} MiB", bytes as f64 / MIB)
    } else {
        format!("{:.1} GiB", bytes as f64 / MIB / 1024.0)
    }
}

/// Parses a `--max-memory` value: a number with an optional K, M, G or T suffix (powers of
/// 1024, an optional trailing `B` or `iB`), e.g. `512M`, `8G`, `1.5GiB`.
///
/// # Errors
///
/// Text that is not a positive size with an optional K, M, G or T.
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (number, shift) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let shift = match c.to_ascii_uppercase() {
                'K' => 10,
                'M' => 20,
                'G' => 30,
                'T' => 40,
                _ => {
                    return Err(format!(
                        "{text:?} is not a size: write a number with an optional unit K, M, G \
                         or T, e.g. 512M or 8G"
                    ))
                }
            };
            (&t[..i], shift)
        }
        _ => (t, 0),
    };
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a size; write e.g. 512M or 8G"))?;
    let bytes = value * (1u64 << shift) as f64;
    if bytes.is_finite() && bytes > u64::MAX as f64 {
        return Err(format!(
            "{text:?} is more memory than a 64-bit machine can address (16 EiB); write e.g. 8G"
        ));
    }
    if !bytes.is_finite() || bytes < 1.0 {
        return Err(format!(
            "{text:?}: a memory budget must be a positive size, e.g. 8G"
        ));
    }
    Ok(bytes as u64)
}

/// Keeps the memory reserved by frames in flight within a total. Waiting is by running
/// other pending work (rayon's `yield_now`), never by blocking a worker thread; a thread
/// that already holds a reservation (work it picked up while waiting inside a frame) is
/// let through, since the frame beneath it cannot finish until it does.
#[derive(Debug)]
pub struct Gate {
    total: u64,
    used: Mutex<u64>,
}

thread_local! {
    /// Reservations this thread holds now.
    static HELD: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

impl Gate {
    #[must_use]
    pub fn new(total: u64) -> Self {
        Gate {
            total,
            used: Mutex::new(0),
        }
    }

    /// Reserves `bytes`, waiting until the frames in flight leave room. A request larger
    /// than the whole budget is granted only when nothing else is reserved (the reader
    /// refuses such frames before they get here).
    pub fn reserve(&self, bytes: u64) -> Reservation<'_> {
        wait_for(|| self.try_reserve(bytes))
    }

    fn try_reserve(&self, bytes: u64) -> Option<Reservation<'_>> {
        let mut used = self.used.lock().unwrap_or_else(|e| e.into_inner());
        let nested = HELD.get() > 0;
        if *used == 0 || nested || used.saturating_add(bytes) <= self.total {
            *used = used.saturating_add(bytes);
            HELD.set(HELD.get() + 1);
            Some(Reservation { gate: self, bytes })
        } else {
            None
        }
    }

    /// Reserves `bytes` for a frame that could not allocate its memory beside the frames
    /// in flight: it waits until nothing else is reserved, so that it runs alone. None when
    /// this thread already holds a reservation (the frame beneath it cannot finish until
    /// this one does): running alone is then impossible.
    pub fn reserve_alone(&self, bytes: u64) -> Option<Reservation<'_>> {
        if HELD.get() > 0 {
            return None;
        }
        Some(wait_for(|| {
            let mut used = self.used.lock().unwrap_or_else(|e| e.into_inner());
            (*used == 0).then(|| {
                *used = bytes.max(self.total.saturating_add(1));
                HELD.set(HELD.get() + 1);
                Reservation {
                    gate: self,
                    bytes: *used,
                }
            })
        }))
    }

    /// Bytes reserved now.
    pub fn used(&self) -> u64 {
        *self.used.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Tries `attempt` until it gives a value, running other pending rayon work on this thread
/// between tries (sleeping a millisecond when there is none): how the gate waits, never by
/// blocking a worker.
fn wait_for<T>(mut attempt: impl FnMut() -> Option<T>) -> T {
    loop {
        if let Some(v) = attempt() {
            return v;
        }
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => {}
            _ => std::thread::sleep(std::time::Duration::from_millis(1)),
        }
    }
}

/// Memory held for one frame; released when dropped.
#[derive(Debug)]
pub struct Reservation<'g> {
    gate: &'g Gate,
    bytes: u64,
}

impl Drop for Reservation<'_> {
    fn drop(&mut self) {
        let mut used = self.gate.used.lock().unwrap_or_else(|e| e.into_inner());
        *used = used.saturating_sub(self.bytes);
        HELD.set(HELD.get().saturating_sub(1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The huge-page advice leaves what the memory holds as it was, for any start and
    /// length (a destructive advice such as MADV_DONTNEED would zero the pages).
    #[test]
    fn huge_page_advice_keeps_the_contents() {
        let mut v: Vec<u32> = (0..3_000_000u32)
            .map(|i| i.wrapping_mul(2_654_435_761))
            .collect();
        let expected = v.clone();
        let bytes = v.len() * 4;
        for (offset, len) in [(0, bytes), (1, bytes - 1), (4097, 3 << 20), (0, 10), (5, 0)] {
            // SAFETY: every offset is within the vector's buffer, and offset + len within it.
            advise_huge_pages(unsafe { v.as_mut_ptr().cast::<u8>().add(offset) }, len);
        }
        assert!(v == expected);
    }

    /// The budget counts what a variance cut's tables hold for a frame with dark pixels
    /// (so with a count table), to within the byte it rounds up.
    #[test]
    fn the_budget_counts_the_tables_bytes() {
        let (w, h) = (2048usize, 1024usize);
        let mut p = crate::probe::Probe::constant(w, h, [1.0; 3]);
        *p.at_mut(5, 5) = [0.0; 3];
        let e = crate::cut::sat::EnergyTable::new(&p);
        let m = crate::cut::variance::MomentTable::new(&p);
        let held = (e.bytes() + m.bytes()) as f64 / (w * h) as f64;
        let counted = TABLE_BYTES_PER_PIXEL as f64;
        assert!(
            held <= counted && held > counted - 1.0,
            "{held} held, {counted} counted"
        );
    }

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("8G"), Ok(8 << 30));
        assert_eq!(parse_bytes("8GiB"), Ok(8 << 30));
        assert_eq!(parse_bytes("1.5g"), Ok(3 << 29));
        assert_eq!(parse_bytes("4096"), Ok(4096));
        for bad in ["", "x", "-1G", "0", "8Q", "nanG", "1e30T"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_gate_keeps_reservations_within_the_total() {
        let gate = Gate::new(100);
        let a = gate.try_reserve(60);
        assert!(a.is_some());
        // Another thread may not pass 100 while 60 are held...
        std::thread::scope(|s| {
            s.spawn(|| assert!(gate.try_reserve(50).is_none()));
        });
        drop(a);
        // ... and may once they are released; alone, even an oversized request passes.
        std::thread::scope(|s| {
            s.spawn(|| assert!(gate.try_reserve(150).is_some()));
        });
        assert_eq!(gate.used(), 0);
        assert!(default_budget() > 0);
    }
}
