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

/// What [`KeyedJob::poll`] found.
pub(crate) enum Outcome<K, T> {
    /// Nothing new.
    Nothing,
    /// The job for this key finished with this result.
    Done(K, T),
    /// The job for this key ended without a result.
    Lost(K),
}

/// A computation for a key on a background thread: started when a key is asked for that
/// is not already running, replaced when another key is asked for, and polled once per
/// frame. The key says what the result is for (a scene generation, the methods compared,
/// an image), so a result for a key no longer wanted can be told apart.
pub(crate) struct KeyedJob<K, T> {
    running: Option<(K, Job<T>)>,
}

impl<K, T> Default for KeyedJob<K, T> {
    fn default() -> Self {
        KeyedJob { running: None }
    }
}

impl<K: Clone + PartialEq, T: Send + 'static> KeyedJob<K, T> {
    /// Runs `work` for `key` unless a job for `key` is already running; a job for another
    /// key is abandoned.
    pub(crate) fn want(
        &mut self,
        key: K,
        what: impl Into<String>,
        ctx: &egui::Context,
        work: impl FnOnce() -> T + Send + 'static,
    ) {
        if self.running_for(&key) {
            return;
        }
        self.running = Some((key, Job::spawn(what, ctx, work)));
    }

    /// Takes a finished job's result.
    pub(crate) fn poll(&mut self) -> Outcome<K, T> {
        let Some((key, job)) = &self.running else {
            return Outcome::Nothing;
        };
        let outcome = match job.poll() {
            Poll::Pending => return Outcome::Nothing,
            Poll::Done(v) => Outcome::Done(key.clone(), v),
            Poll::Lost => Outcome::Lost(key.clone()),
        };
        self.running = None;
        outcome
    }

    /// Whether a job for `key` is running.
    pub(crate) fn running_for(&self, key: &K) -> bool {
        self.running.as_ref().is_some_and(|(k, _)| k == key)
    }

    /// Whether any job is running.
    pub(crate) fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// The progress line of the running job.
    pub(crate) fn label(&self) -> Option<String> {
        self.running.as_ref().map(|(_, j)| j.label())
    }

    /// Abandons the running job (its thread finishes unheard).
    pub(crate) fn cancel(&mut self) {
        self.running = None;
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

    fn settle<K: Clone + PartialEq, T: Send + 'static>(job: &mut KeyedJob<K, T>) -> Outcome<K, T> {
        for _ in 0..1000 {
            match job.poll() {
                Outcome::Nothing if job.is_running() => {
                    std::thread::sleep(std::time::Duration::from_millis(2))
                }
                other => return other,
            }
        }
        Outcome::Nothing
    }

    #[test]
    fn a_keyed_job_runs_once_per_key_and_drops_an_abandoned_one() {
        let ctx = egui::Context::default();
        let mut job: KeyedJob<u32, u32> = KeyedJob::default();
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        // A job for key 1 that waits; asking for key 1 again starts nothing new.
        job.want(1, "one", &ctx, move || {
            let _ = rx.recv();
            1
        });
        job.want(1, "one again", &ctx, || 99);
        assert!(job.running_for(&1));
        assert!(job.label().is_some_and(|l| l.starts_with("one … ")));
        // Key 2 replaces it: key 1's result never arrives.
        job.want(2, "two", &ctx, || 2);
        let _ = tx.send(());
        assert!(matches!(settle(&mut job), Outcome::Done(2, 2)));
        assert!(!job.is_running());
        job.want(3, "failing", &ctx, || panic!("on purpose"));
        assert!(matches!(settle(&mut job), Outcome::Lost(3)));
    }
}
