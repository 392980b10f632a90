//! Which iceoryx2 calls of the real-time path allocate (docs/realtime.md: 0.9.3's send_copy and
//! receive were measured allocation-free; this test keeps checking, and covers the idle paths),
//! and that a monitor joining mid-run costs the real-time thread nothing (telemetry goes out on
//! a thread of its own).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Duration;

use iceoryx2::prelude::*;
use runtime::telemetry::TelemetryThread;
use shared::ports::{RuntimePorts, TelemetryPorts, TelemetryPublisher};
use shared::wire::{Command, RobotState, Telemetry, service, telemetry_events};

struct Counting;
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        // SAFETY: the caller's contract is System's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count(f: impl FnOnce()) -> usize {
    let a0 = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get) - a0
}

#[test]
fn the_real_time_paths_of_iceoryx2_allocate_nothing() {
    let name = format!("cagecoopt-test/alloc-{}", std::process::id());
    let ports = RuntimePorts::open(&name).unwrap();
    // The robot's side, in the same process: publishes states, reads commands.
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let states = node
        .service_builder(&ServiceName::new(&format!("{name}/{}", service::STATE_SUFFIX)).unwrap())
        .publish_subscribe::<RobotState>()
        .history_size(service::HISTORY)
        .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
        .open_or_create()
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let commands = node
        .service_builder(&ServiceName::new(&format!("{name}/{}", service::COMMAND_SUFFIX)).unwrap())
        .publish_subscribe::<Command>()
        .history_size(service::HISTORY)
        .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
        .open_or_create()
        .unwrap()
        .subscriber_builder()
        .create()
        .unwrap();
    // Warm up: connections are set up on first use, signal handling on the first wait.
    let _ = ports.node.wait(Duration::ZERO);
    for seq in 1..=100 {
        states
            .send_copy(RobotState {
                seq,
                ..RobotState::ZERO
            })
            .unwrap();
        ports.newest_state().unwrap();
        ports
            .publish(&Command {
                seq,
                ..Command::ZERO
            })
            .unwrap();
        while commands.receive().unwrap().is_some() {}
    }
    let busy = count(|| {
        for seq in 101..=10_100 {
            states
                .send_copy(RobotState {
                    seq,
                    ..RobotState::ZERO
                })
                .unwrap();
            assert_eq!(ports.newest_state().unwrap().map(|s| s.seq), Some(seq));
            ports
                .publish(&Command {
                    seq,
                    ..Command::ZERO
                })
                .unwrap();
            while commands.receive().unwrap().is_some() {}
        }
    });
    let idle_receive = count(|| {
        for _ in 0..10_000 {
            assert!(ports.newest_state().unwrap().is_none());
        }
    });
    let node_wait = count(|| {
        for _ in 0..10_000 {
            let _ = ports.node.wait(Duration::ZERO);
        }
    });
    assert_eq!(
        (busy, idle_receive, node_wait),
        (0, 0, 0),
        "allocations: 10k state+command round trips, 10k empty receives, 10k node.wait(0)"
    );
}

#[test]
fn a_monitor_that_joins_mid_run_costs_the_real_time_thread_nothing() {
    let name = format!("cagecoopt-test/telemetry-{}", std::process::id());
    // The premise: a publisher's first send after a subscriber joined connects to it, and
    // allocates, on the sending thread.
    let direct = TelemetryPublisher::open(&format!("{name}-direct")).unwrap();
    direct.publish(&Telemetry::ZERO).unwrap();
    let _joined = TelemetryPorts::open(&format!("{name}-direct")).unwrap();
    let connecting = count(|| direct.publish(&Telemetry::ZERO).unwrap());
    assert!(
        connecting > 0,
        "iceoryx2 connected a new subscriber without allocating"
    );

    // Through the telemetry thread: 20 messages with nobody listening, then a monitor joins for
    // 20 more; one event is raised while it listens.
    let (mut out, publishing) = TelemetryThread::spawn(&name).unwrap();
    let mut monitor: Option<TelemetryPorts> = None;
    let (mut sending, mut heard) = (0, Vec::<Telemetry>::new());
    for seq in 1..=40u64 {
        if seq == 21 {
            monitor = Some(TelemetryPorts::open(&name).unwrap());
        }
        let t = Telemetry {
            seq,
            events: if seq == 30 {
                telemetry_events::CAGE_BREAK
            } else {
                0
            },
            ..Telemetry::ZERO
        };
        sending += count(|| out.send(t));
        // Time for the thread to take some messages; which ones it takes does not matter.
        std::thread::sleep(Duration::from_millis(3));
        if let Some(m) = &monitor {
            m.drain(|t| heard.push(*t)).unwrap();
        }
    }
    let sent = publishing.finish().unwrap();
    monitor.unwrap().drain(|t| heard.push(*t)).unwrap();
    let seen: Vec<u64> = heard.iter().map(|t| t.seq).collect();
    let events = heard.iter().fold(0, |e, t| e | t.events);
    assert_eq!(sending, 0, "allocations handing 40 messages over");
    assert!(sent >= 1, "{sent} messages sent");
    // The last message is always sent, and an event survives the messages the thread skipped.
    assert_eq!(seen.last(), Some(&40), "{seen:?}");
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    assert_eq!(events, telemetry_events::CAGE_BREAK, "{seen:?}");
}
