//! Work on a background thread, polled by the UI every frame: loading a file, preparing an
//! upload (tangents, method differences, texture mips), comparing two methods, decoding a
//! texture. The UI stays live meanwhile and shows what is running.

use std::sync::mpsc;
use std::time::Instant;

use eframe::egui;

/// A computation running on its own thread.
pub(crate) struct Job<T> {
    what: String,
    started: Instant,
    rx: mpsc::Receiver<T>,
}

/// What [`Job::poll`] found.
pub(crate) enum Poll<T> {
    /// Still running.
    Pending,
    /// Finished with this result.
    Done(T),
    /// The thread ended without a result (it panicked, or could not be started).
    Lost,
}

impl<T: Send + 'static> Job<T> {
    /// Starts `work` on a new thread; `ctx` is asked to repaint when it is done.
    pub(crate) fn spawn(
        what: impl Into<String>,
        ctx: &egui::Context,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Self {
        let (tx, rx) = mpsc::channel();
        let ctx = ctx.clone();
        // A thread that cannot be started drops `tx`: the job reads as lost.
        let _ = std::thread::Builder::new()
            .name("tbn-job".into())
            .spawn(move || {
                let result = work();
                let _ = tx.send(result);
                ctx.request_repaint();
            });
        Job {
            what: what.into(),
            started: Instant::now(),
            rx,
        }
    }

    /// The result, once it is there (later calls after `Done` read as `Lost`).
    pub(crate) fn poll(&self) -> Poll<T> {
        match self.rx.try_recv() {
            Ok(v) => Poll::Done(v),
            Err(mpsc::TryRecvError::Empty) => Poll::Pending,
            Err(mpsc::TryRecvError::Disconnected) => Poll::Lost,
        }
    }

    /// What is running and for how long, for the progress line.
    pub(crate) fn label(&self) -> String {
        format!(
            "{} … {:.1} s",
            self.what,
            self.started.elapsed().as_secs_f32()
        )
    }

    /// How long the job has been running.
    pub(crate) fn elapsed(&self) -> std::time::Duration {
        self.started.elapsed()
    }

    /// What the job does.
    pub(crate) fn what(&self) -> &str {
        &self.what
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wait<T: Send + 'static>(job: &Job<T>) -> Poll<T> {
        for _ in 0..1000 {
            match job.poll() {
                Poll::Pending => std::thread::sleep(std::time::Duration::from_millis(2)),
                other => return other,
            }
        }
        Poll::Pending
    }

    #[test]
    fn results_arrive_and_panics_are_reported_as_lost() {
        let ctx = egui::Context::default();
        let job = Job::spawn("adding", &ctx, || 2 + 2);
        assert!(matches!(wait(&job), Poll::Done(4)));
        assert!(job.label().starts_with("adding … "));
        // A panicking job must not take the UI with it.
        let job: Job<u32> = Job::spawn("failing", &ctx, || panic!("on purpose"));
        assert!(matches!(wait(&job), Poll::Lost));
    }
}
