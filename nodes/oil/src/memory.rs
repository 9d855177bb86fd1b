//! What memory the machine has left for a job that holds its data in memory
//! (`oil train-perception` reads every dataset it is given into RAM): read
//! from Linux's /proc/meminfo, so a job too big for the machine stops with
//! a clear error before it starts instead of being killed halfway.

use anyhow::{bail, Result};

/// Bytes a new allocation can still get without the kernel killing
/// something: `MemAvailable` plus `SwapFree`, from a /proc/meminfo text.
/// `None` when the text has no `MemAvailable` line (an old kernel, or
/// not Linux).
pub fn available_from_meminfo(meminfo: &str) -> Option<u64> {
    let field = |name: &str| -> Option<u64> {
        let line = meminfo.lines().find(|l| l.split(':').next() == Some(name))?;
        let mut words = line.split(':').nth(1)?.split_whitespace();
        let value: u64 = words.next()?.parse().ok()?;
        match words.next() {
            Some("kB") => Some(value.saturating_mul(1024)),
            None => Some(value),
            Some(_) => None,
        }
    };
    Some(field("MemAvailable")?.saturating_add(field("SwapFree").unwrap_or(0)))
}

/// This machine's available memory ([`available_from_meminfo`]); `None`
/// where /proc/meminfo cannot be read.
pub fn available() -> Option<u64> {
    available_from_meminfo(&std::fs::read_to_string("/proc/meminfo").ok()?)
}

/// Refuses `what` when it needs more than `available` bytes, saying both in GB.
pub fn check_fits(what: &str, needed: u64, available: u64) -> Result<()> {
    if needed > available {
        bail!(
            "{what} need {:.1} GB of memory and {:.1} GB is available: give fewer datasets (or a machine with more memory)",
            needed as f64 / 1e9,
            available as f64 / 1e9
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MEMINFO: &str = "MemTotal:       24000000 kB\nMemFree:         1000000 kB\nMemAvailable:   12000000 kB\nBuffers:          100000 kB\nSwapTotal:       2000000 kB\nSwapFree:        1500000 kB\n";

    #[test]
    fn available_memory_is_mem_available_and_free_swap() {
        assert_eq!(available_from_meminfo(MEMINFO), Some((12_000_000 + 1_500_000) * 1024));
        let no_swap = "MemTotal: 100 kB\nMemAvailable: 60 kB\n";
        assert_eq!(available_from_meminfo(no_swap), Some(60 * 1024));
        // MemFree alone is not what can be had (the page cache gives way): no guess.
        assert_eq!(available_from_meminfo("MemTotal: 100 kB\nMemFree: 60 kB\n"), None);
        assert_eq!(available_from_meminfo("MemAvailable: lots kB\n"), None);
        assert_eq!(available_from_meminfo("MemAvailable: 60 MB\n"), None);
        assert_eq!(available_from_meminfo(""), None);
    }

    #[test]
    fn a_job_bigger_than_the_memory_left_is_refused_saying_both() {
        assert!(check_fits("274523 views", 11_900_000_000, 12_000_000_000).is_ok());
        let err = check_fits("274523 views of 90x160", 11_900_000_000, 8_100_000_000).unwrap_err().to_string();
        assert!(err.contains("274523 views of 90x160 need 11.9 GB") && err.contains("8.1 GB is available"), "{err}");
    }
}
