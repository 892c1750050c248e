//! [`Generator`]: synthesis on a background thread, so the UI never waits for the pipeline.
//!
//! Each [`Slot`] (the main motion, and the second mass in compare mode) wants only its newest
//! request. Submitting supersedes whatever that slot had queued and cancels the job it is
//! running at the job's next stage boundary ([`macs::Pipeline::synthesize_observed`]), so
//! dragging the mass slider never piles up work: the motion shown is always that of the last
//! value, at most one pipeline stage plus one synthesis after the drag stops.

use std::any::Any;
use std::ops::ControlFlow;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use macs::{Request, Stage};

/// Which motion a job is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// The motion in the (left) main view.
    Main = 0,
    /// The second mass of compare mode.
    Compare = 1,
}

const SLOTS: [Slot; 2] = [Slot::Main, Slot::Compare];

/// The synthesis a [`Generator`] runs: a request and a stage observer in, a motion (or an
/// error message) out. The viewer passes the pipeline; tests pass a stand-in.
pub type Synthesize<T> = dyn Fn(&Request, &Observer<'_>) -> Result<T, String> + Send + Sync;

/// What a synthesis calls as each stage starts; `Break` stops it.
pub type Observer<'a> = dyn Fn(Stage) -> ControlFlow<()> + Sync + 'a;

/// A finished job, handed to the UI once.
#[derive(Debug)]
pub struct Finished<T> {
    /// The motion, or why there is none.
    pub result: Result<T, String>,
    /// From submission to the end of the synthesis.
    pub latency: Duration,
}

/// Where the newest job of a slot stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Nothing queued or running for the slot.
    Idle,
    /// Waiting for the worker.
    Queued,
    /// Running the stage.
    Running(Stage),
}

struct Job {
    id: u64,
    request: Request,
    submitted: Instant,
}

struct State<T> {
    /// Id of the newest job submitted to each slot; a job whose id is not this is stale.
    latest: [u64; 2],
    pending: [Option<Job>; 2],
    running: Option<(Slot, u64, Stage)>,
    finished: [Option<Finished<T>>; 2],
    shutdown: bool,
}

struct Shared<T> {
    state: Mutex<State<T>>,
    wake: Condvar,
    synthesize: Box<Synthesize<T>>,
    /// Called when a result is ready (the UI asks egui for a repaint).
    notify: Box<dyn Fn() + Send + Sync>,
}

impl<T> Shared<T> {
    /// The state even after a panic elsewhere: every update leaves it consistent.
    fn lock(&self) -> MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// A background worker that synthesizes the newest request of each [`Slot`].
pub struct Generator<T: Send + 'static> {
    shared: Arc<Shared<T>>,
    worker: Option<JoinHandle<()>>,
    next_id: u64,
}

impl<T: Send + 'static> Generator<T> {
    /// Starts the worker thread and the pool it synthesizes on ([`crate::background`]).
    pub fn new(
        synthesize: Box<Synthesize<T>>,
        notify: Box<dyn Fn() + Send + Sync>,
    ) -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                latest: [0; 2],
                pending: [None, None],
                running: None,
                finished: [None, None],
                shutdown: false,
            }),
            wake: Condvar::new(),
            synthesize,
            notify,
        });
        let pool = crate::background::synthesis_pool().map_err(std::io::Error::other)?;
        let worker = {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("macs-synthesis".into())
                .spawn(move || work(&shared, &pool))?
        };
        Ok(Self {
            shared,
            worker: Some(worker),
            next_id: 1,
        })
    }

    /// Queues `request` for `slot`, superseding the slot's queued job and cancelling its running
    /// one; an unfetched result of the slot is dropped too, as it is now outdated.
    pub fn submit(&mut self, slot: Slot, request: Request) {
        let id = self.next_id;
        self.next_id += 1;
        let mut state = self.shared.lock();
        state.latest[slot as usize] = id;
        state.finished[slot as usize] = None;
        state.pending[slot as usize] = Some(Job {
            id,
            request,
            submitted: Instant::now(),
        });
        drop(state);
        self.shared.wake.notify_all();
    }

    /// Forgets the slot's work: cancels what runs, drops what is queued or finished.
    pub fn clear(&mut self, slot: Slot) {
        let mut state = self.shared.lock();
        state.latest[slot as usize] = 0;
        state.pending[slot as usize] = None;
        state.finished[slot as usize] = None;
    }

    /// The slot's result, if one finished since the last call.
    pub fn take_finished(&self, slot: Slot) -> Option<Finished<T>> {
        self.shared.lock().finished[slot as usize].take()
    }

    /// Where the newest job of `slot` stands.
    pub fn progress(&self, slot: Slot) -> Progress {
        let state = self.shared.lock();
        match state.running {
            Some((s, id, stage)) if s == slot && id == state.latest[slot as usize] => {
                Progress::Running(stage)
            }
            _ if state.pending[slot as usize].is_some() => Progress::Queued,
            _ => Progress::Idle,
        }
    }
}

/// How long dropping a [`Generator`] waits for its worker to stop. A synthesis stops at its
/// next stage, which with the full DDPM sampler can be seconds away; closing the window must
/// not hang that long, and a worker left running holds nothing that outlives the process.
const SHUTDOWN_WAIT: Duration = Duration::from_millis(250);

impl<T: Send + 'static> Drop for Generator<T> {
    fn drop(&mut self) {
        self.shared.lock().shutdown = true;
        self.shared.wake.notify_all();
        let Some(worker) = self.worker.take() else {
            return;
        };
        let start = Instant::now();
        while !worker.is_finished() {
            if start.elapsed() > SHUTDOWN_WAIT {
                return; // detached: it stops at its next stage, or with the process
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        // A panicked worker has nothing left to clean up.
        let _ = worker.join();
    }
}

/// Runs each slot's newest job on `pool`, below the UI's priority.
fn work<T: Send>(shared: &Shared<T>, pool: &rayon::ThreadPool) {
    loop {
        let (slot, job) = {
            let mut state = shared.lock();
            loop {
                if state.shutdown {
                    return;
                }
                let next = SLOTS
                    .into_iter()
                    .find_map(|slot| state.pending[slot as usize].take().map(|job| (slot, job)));
                if let Some(next) = next {
                    state.running = Some((next.0, next.1.id, Stage::Trajectory));
                    break next;
                }
                state = shared
                    .wake
                    .wait(state)
                    .unwrap_or_else(PoisonError::into_inner);
            }
        };
        let cancelled = AtomicBool::new(false);
        let observer = |stage: Stage| {
            let mut state = shared.lock();
            if state.shutdown || state.latest[slot as usize] != job.id {
                cancelled.store(true, Ordering::Relaxed);
                return ControlFlow::Break(());
            }
            state.running = Some((slot, job.id, stage));
            ControlFlow::Continue(())
        };
        // A panic in the synthesis would end this thread and leave the slot "running" for
        // good, with every later request queued behind it: it becomes the job's error instead.
        let result = pool.install(|| {
            panic::catch_unwind(AssertUnwindSafe(|| {
                (shared.synthesize)(&job.request, &observer)
            }))
            .unwrap_or_else(|payload| Err(panic_message(payload.as_ref())))
        });
        let mut state = shared.lock();
        state.running = None;
        if !cancelled.load(Ordering::Relaxed) && state.latest[slot as usize] == job.id {
            state.finished[slot as usize] = Some(Finished {
                result,
                latency: job.submitted.elapsed(),
            });
            drop(state);
            (shared.notify)();
        }
    }
}

/// What a user is told of a synthesis that panicked: the panic's own text, when it has one.
fn panic_message(payload: &(dyn Any + Send)) -> String {
    let text = payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("no message");
    format!("the synthesis failed unexpectedly ({text}); please report it")
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use std::sync::atomic::AtomicUsize;

    use macs::core::action::Action;

    use super::*;

    /// A stand-in synthesis: four stages of `stage_ms` each, returning the request's mass.
    /// Records how many syntheses started and how many ran to the end.
    fn generator(stage_ms: u64) -> (Generator<f64>, Arc<[AtomicUsize; 2]>) {
        let counts = Arc::new([AtomicUsize::new(0), AtomicUsize::new(0)]);
        let seen = Arc::clone(&counts);
        let synthesize = move |request: &Request, observe: &Observer<'_>| {
            seen[0].fetch_add(1, Ordering::SeqCst);
            for stage in Stage::ALL {
                if observe(stage).is_break() {
                    return Err(format!("cancelled at {stage}"));
                }
                std::thread::sleep(Duration::from_millis(stage_ms));
            }
            seen[1].fetch_add(1, Ordering::SeqCst);
            Ok(request.mass_kg)
        };
        let generator = Generator::new(Box::new(synthesize), Box::new(|| {})).unwrap();
        (generator, counts)
    }

    fn wait_for<T: Send>(generator: &Generator<T>, slot: Slot) -> Finished<T> {
        let start = Instant::now();
        loop {
            if let Some(done) = generator.take_finished(slot) {
                return done;
            }
            assert!(start.elapsed() < Duration::from_secs(20), "no result");
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn wait_until_running<T: Send>(generator: &Generator<T>, slot: Slot) {
        let start = Instant::now();
        while !matches!(generator.progress(slot), Progress::Running(_)) {
            assert!(start.elapsed() < Duration::from_secs(20), "never ran");
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    #[test]
    fn a_job_runs_in_the_background_and_delivers_once() {
        let (mut generator, counts) = generator(1);
        generator.submit(Slot::Main, Request::new(2.0, Action::Lift));
        let done = wait_for(&generator, Slot::Main);
        assert_eq!(done.result, Ok(2.0));
        assert!(
            generator.take_finished(Slot::Main).is_none(),
            "delivered once"
        );
        assert_eq!(generator.progress(Slot::Main), Progress::Idle);
        assert_eq!(counts[1].load(Ordering::SeqCst), 1);
    }

    #[test]
    fn a_panicking_synthesis_becomes_an_error_and_the_worker_goes_on() {
        let synthesize = |request: &Request, _: &Observer<'_>| {
            assert!(request.mass_kg < 3.0, "too heavy for this stand-in");
            Ok(request.mass_kg)
        };
        let mut generator = Generator::new(Box::new(synthesize), Box::new(|| {})).unwrap();
        generator.submit(Slot::Main, Request::new(4.0, Action::Lift));
        let error = wait_for(&generator, Slot::Main).result.unwrap_err();
        assert!(error.contains("too heavy for this stand-in"), "{error}");
        assert_eq!(generator.progress(Slot::Main), Progress::Idle);
        generator.submit(Slot::Main, Request::new(2.0, Action::Lift));
        assert_eq!(wait_for(&generator, Slot::Main).result, Ok(2.0));
    }

    #[test]
    fn a_new_request_cancels_the_running_one_at_its_next_stage() {
        let (mut generator, counts) = generator(40);
        generator.submit(Slot::Main, Request::new(0.2, Action::Lift));
        wait_until_running(&generator, Slot::Main);
        generator.submit(Slot::Main, Request::new(5.0, Action::Lift));
        let done = wait_for(&generator, Slot::Main);
        assert_eq!(done.result, Ok(5.0), "only the newest request is delivered");
        assert_eq!(counts[0].load(Ordering::SeqCst), 2, "two started");
        assert_eq!(
            counts[1].load(Ordering::SeqCst),
            1,
            "the first was cancelled"
        );
        // It cannot have waited for the full first job: at most one stage of it ran on.
        assert!(
            done.latency < Duration::from_millis(40 * 4 + 40 + 150),
            "{:?}",
            done.latency
        );
    }

    #[test]
    fn a_burst_of_requests_runs_only_the_first_and_the_last() {
        let (mut generator, counts) = generator(20);
        generator.submit(Slot::Main, Request::new(0.1, Action::Move));
        wait_until_running(&generator, Slot::Main);
        for i in 1..=50 {
            generator.submit(
                Slot::Main,
                Request::new(0.1 + f64::from(i) * 0.1, Action::Move),
            );
        }
        let done = wait_for(&generator, Slot::Main);
        assert!((done.result.unwrap() - 5.1).abs() < 1e-9);
        assert_eq!(
            counts[0].load(Ordering::SeqCst),
            2,
            "the queued 49 were superseded"
        );
    }

    #[test]
    fn the_two_slots_do_not_supersede_each_other() {
        let (mut generator, _) = generator(5);
        generator.submit(Slot::Main, Request::new(0.2, Action::Pass));
        generator.submit(Slot::Compare, Request::new(5.0, Action::Pass));
        assert_eq!(wait_for(&generator, Slot::Main).result, Ok(0.2));
        assert_eq!(wait_for(&generator, Slot::Compare).result, Ok(5.0));
    }

    #[test]
    fn clearing_a_slot_drops_its_work() {
        let (mut generator, counts) = generator(30);
        generator.submit(Slot::Compare, Request::new(5.0, Action::Pass));
        wait_until_running(&generator, Slot::Compare);
        generator.clear(Slot::Compare);
        std::thread::sleep(Duration::from_millis(200));
        assert!(generator.take_finished(Slot::Compare).is_none());
        assert_eq!(generator.progress(Slot::Compare), Progress::Idle);
        assert_eq!(counts[1].load(Ordering::SeqCst), 0);
    }

    #[test]
    fn dropping_the_generator_stops_its_worker() {
        let (mut generator, counts) = generator(50);
        generator.submit(Slot::Main, Request::new(1.0, Action::Hold));
        wait_until_running(&generator, Slot::Main);
        drop(generator);
        assert_eq!(
            counts[1].load(Ordering::SeqCst),
            0,
            "cancelled, not finished"
        );
    }

    #[test]
    fn closing_does_not_wait_out_a_long_stage() {
        // A stage of the full DDPM sampler can take seconds; the window closes at once.
        let (mut generator, counts) = generator(5000);
        generator.submit(Slot::Main, Request::new(1.0, Action::Hold));
        wait_until_running(&generator, Slot::Main);
        let start = Instant::now();
        drop(generator);
        let waited = start.elapsed();
        assert!(waited < Duration::from_millis(2500), "{waited:?}");
        assert_eq!(counts[1].load(Ordering::SeqCst), 0);
    }
}
