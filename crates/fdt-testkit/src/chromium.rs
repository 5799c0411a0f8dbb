//! Opening an HTML page in headless Chromium, as a browser user would, and keeping what it
//! logged and a screenshot.
//!
//! Use after [`tool::require(&CHROMIUM, …)`](crate::tool::require). The flags are those that
//! keep Chromium from reaching the network or needing a display; the console log goes to
//! stderr so that page errors can be checked.

use crate::tool::CHROMIUM;
use std::path::Path;
use std::process::Command;

/// What Chromium left after loading a page.
#[derive(Debug, Clone)]
pub struct PageRun {
    /// Chromium's stderr, with the page's console messages in it.
    pub log: String,
    /// The PNG screenshot, or why there is none.
    pub screenshot: Result<Vec<u8>, String>,
}

impl PageRun {
    /// The log lines that are console messages or uncaught exceptions of the page.
    pub fn console_messages(&self) -> Vec<&str> {
        self.log
            .lines()
            .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
            .collect()
    }
}

/// Loads `page` (a local file) in headless Chromium with a `width`×`height` window and takes a
/// screenshot. `work` is a scratch folder (the browser profile and the picture go there).
/// Panics when Chromium cannot be started.
pub fn open_page(page: &Path, work: &Path, width: u32, height: u32) -> PageRun {
    let profile = work.join("chromium-profile");
    let shot = work.join("chromium-shot.png");
    let o = Command::new(CHROMIUM.program)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--hide-scrollbars",
        ])
        .arg(format!("--window-size={width},{height}"))
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs");
    let log = String::from_utf8_lossy(&o.stderr).into_owned();
    let screenshot = std::fs::read(&shot).map_err(|e| format!("no screenshot ({e})"));
    PageRun { log, screenshot }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn console_lines_are_picked_out_of_the_log() {
        let run = PageRun {
            log: "[1:2:INFO] started\n[3:4:INFO:CONSOLE(12)] \"boom\"\nUncaught TypeError\n".into(),
            screenshot: Err("none".into()),
        };
        assert_eq!(run.console_messages().len(), 2);
    }
}
