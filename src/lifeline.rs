//! Ending `serve` with the process that started it: an embedded server (one a
//! Python client starts for its envs) must not outlive its parent, however the
//! parent ends (a normal exit, an exception, SIGKILL). Two lifelines, either of which
//! ends the server gracefully:
//! - `--parent-pid PID`: the server exits once PID is no longer its parent (the
//!   parent died and the server was re-parented), checked every 200 ms. This
//!   survives processes that inherited the parent's descriptors (forked workers).
//! - `--exit-with-stdin`: the server exits when its standard input reaches end of
//!   file, which the kernel delivers when the last holder of the pipe's write end
//!   exits, on every platform.

use std::io::Read;
use std::time::Duration;

/// How often the parent is checked.
const PARENT_POLL: Duration = Duration::from_millis(200);

/// Resolves once `pid` is no longer this process's parent.
pub async fn parent_gone(pid: u32) {
    loop {
        #[cfg(unix)]
        if std::os::unix::process::parent_id() != pid {
            tracing::info!(parent = pid, "parent process gone");
            return;
        }
        tokio::time::sleep(PARENT_POLL).await;
    }
}

/// Resolves once standard input reaches end of file (or fails).
pub async fn stdin_closed() {
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    std::thread::Builder::new()
        .name("stdin-lifeline".into())
        .spawn(move || {
            let mut buf = [0u8; 256];
            let mut stdin = std::io::stdin().lock();
            while matches!(stdin.read(&mut buf), Ok(n) if n > 0) {}
            let _ = tx.send(());
        })
        .expect("spawning a thread");
    let _ = rx.await;
    tracing::info!("standard input closed");
}

/// Resolves when the first of the requested lifelines ends; never when none is.
pub async fn ended(parent_pid: Option<u32>, with_stdin: bool) {
    let parent = async {
        match parent_pid {
            Some(pid) => parent_gone(pid).await,
            None => std::future::pending().await,
        }
    };
    let stdin = async { if with_stdin { stdin_closed().await } else { std::future::pending().await } };
    tokio::select! {
        _ = parent => {},
        _ = stdin => {},
    }
}
