//! `runner cache list` and `runner cache clean`: the FMU cache, shown and trimmed.

use std::time::{Duration, SystemTime};

use clap::Subcommand;
use runner::cache::{self, cache_root, Entry};

#[derive(Subcommand)]
pub enum Action {
    /// Lists the unpacked FMUs: model, size, last use, and whether a process has the
    /// FMU loaded now.
    List,
    /// Removes the unpacked FMUs that no running process has loaded (and what an
    /// interrupted unpacking left behind).
    Clean {
        /// Remove only those last used more than DAYS days ago (fractions allowed).
        #[arg(long, value_name = "DAYS", value_parser = days)]
        older_than: Option<Duration>,
    },
}

pub fn run(action: Action) -> anyhow::Result<()> {
    let root = cache_root();
    match action {
        Action::List => {
            let entries = cache::entries(&root)?;
            let total: u64 = entries.iter().map(|e| e.bytes).sum();
            println!(
                "FMU cache {}: {} unpacked FMU{}, {}",
                root.display(),
                entries.len(),
                if entries.len() == 1 { "" } else { "s" },
                size(total)
            );
            for e in &entries {
                println!("  {}", line(e));
            }
        }
        Action::Clean { older_than } => {
            let cleaned = cache::clean(&root, older_than)?;
            for e in &cleaned.removed {
                println!("removed  {}", line(e));
            }
            for e in cleaned.in_use.iter().chain(&cleaned.unknown) {
                println!("kept     {}", line(e));
            }
            let freed: u64 = cleaned.removed.iter().map(|e| e.bytes).sum();
            let mut summary = format!(
                "removed {} unpacked FMU{} ({}) from {}",
                cleaned.removed.len(),
                if cleaned.removed.len() == 1 { "" } else { "s" },
                size(freed),
                root.display()
            );
            if !cleaned.in_use.is_empty() {
                summary += &format!("; kept {} in use", cleaned.in_use.len());
            }
            if !cleaned.unknown.is_empty() {
                summary += &format!(
                    "; kept {} that the file system cannot lock (whether a process uses them \
                     cannot be told)",
                    cleaned.unknown.len()
                );
            }
            if !cleaned.recent.is_empty() {
                summary += &format!("; kept {} used more recently", cleaned.recent.len());
            }
            if cleaned.leftovers > 0 {
                summary += &format!(
                    "; removed {} folder(s) of interrupted unpacking",
                    cleaned.leftovers
                );
            }
            println!("{summary}");
        }
    }
    Ok(())
}

/// `--older-than`: a non-negative number of days.
fn days(text: &str) -> Result<Duration, String> {
    let days: f64 = text
        .parse()
        .map_err(|_| format!("\"{text}\" is not a number of days"))?;
    // `parse` takes "nan" and "inf" too.
    if days.is_nan() {
        return Err(format!("\"{text}\" is not a number of days"));
    }
    if days < 0.0 {
        return Err(format!(
            "\"{text}\": the number of days must be zero or more"
        ));
    }
    Duration::try_from_secs_f64(days * 86_400.0)
        .map_err(|_| format!("\"{text}\": too many days (a Duration holds at most some 2·10^14)"))
}

fn line(e: &Entry) -> String {
    format!(
        "{}  {:<24} {:>9}  used {:<14} {}",
        &e.hash[..12],
        e.model_name.as_deref().unwrap_or("?"),
        size(e.bytes),
        ago(e.last_used),
        match e.in_use {
            Some(true) => "in use",
            Some(false) => "",
            None => "in use? (cannot lock)",
        }
    )
    .trim_end()
    .to_string()
}

fn size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 => format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64),
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{b} B"),
    }
}

fn ago(time: SystemTime) -> String {
    let s = SystemTime::now()
        .duration_since(time)
        .unwrap_or_default()
        .as_secs();
    match s {
        s if s < 120 => format!("{s} s ago"),
        s if s < 7200 => format!("{} min ago", s / 60),
        s if s < 2 * 86_400 => format!("{} h ago", s / 3600),
        s => format!("{} days ago", s / 86_400),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn older_than_takes_a_number_of_days_and_names_what_it_is_not() {
        assert_eq!(days("1.5"), Ok(Duration::from_secs(129_600)));
        assert_eq!(days("0"), Ok(Duration::ZERO));
        for (text, says) in [
            ("soon", "is not a number of days"),
            ("nan", "is not a number of days"),
            ("-1", "must be zero or more"),
            ("-inf", "must be zero or more"),
            ("inf", "too many days"),
            ("1e300", "too many days"),
        ] {
            let e = days(text).unwrap_err();
            assert!(
                e.contains(&format!("\"{text}\"")) && e.contains(says),
                "{text}: {e}"
            );
        }
    }
}
