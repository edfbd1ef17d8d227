//! The engine's transition table, checked against an independent, literal copy of
//! what it should be, through a real `StateMachine` driven into every state.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use vilcap::engine::{EngineEvent as E, EngineState as S, IllegalTransition, StateMachine};

/// The expected table, written out by hand: (state, event, next). Everything not
/// listed is illegal.
const EXPECTED: &[(S, E, S)] = &[
    (S::Idle, E::Start, S::Running),
    // Running
    (S::Running, E::RequestPause, S::Pausing),
    (S::Running, E::Suspend, S::Suspending),
    (S::Running, E::PlanComplete, S::Finishing),
    (S::Running, E::RequestStop, S::Stopping),
    (S::Running, E::RequestAbort, S::Aborting),
    (S::Running, E::Fault, S::Aborting),
    (S::Running, E::RequestHalt, S::Halting),
    // Pausing: the current pose runs to its checkpoint
    (S::Pausing, E::ReachCheckpoint, S::Paused),
    (S::Pausing, E::Suspend, S::Suspending),
    (S::Pausing, E::PlanComplete, S::Finishing),
    (S::Pausing, E::RequestStop, S::Stopping),
    (S::Pausing, E::RequestAbort, S::Aborting),
    (S::Pausing, E::Fault, S::Aborting),
    (S::Pausing, E::RequestHalt, S::Halting),
    // Paused: no fault source, only a person ends it
    (S::Paused, E::Resume, S::Running),
    (S::Paused, E::RequestStop, S::Stopping),
    (S::Paused, E::RequestAbort, S::Aborting),
    (S::Paused, E::RequestHalt, S::Halting),
    // Suspending
    (S::Suspending, E::SuspendComplete, S::Suspended),
    (S::Suspending, E::RequestStop, S::Stopping),
    (S::Suspending, E::RequestAbort, S::Aborting),
    (S::Suspending, E::Fault, S::Aborting),
    (S::Suspending, E::RequestHalt, S::Halting),
    // Suspended
    (S::Suspended, E::ConditionCleared, S::Running),
    (S::Suspended, E::RequestStop, S::Stopping),
    (S::Suspended, E::RequestAbort, S::Aborting),
    (S::Suspended, E::Fault, S::Aborting),
    (S::Suspended, E::RequestHalt, S::Halting),
    // Cleanup states
    (S::Finishing, E::CleanupSucceeded, S::Done),
    (S::Finishing, E::CleanupFailed, S::Broken),
    (S::Finishing, E::RequestHalt, S::Halting),
    (S::Stopping, E::CleanupSucceeded, S::Stopped),
    (S::Stopping, E::CleanupFailed, S::Broken),
    (S::Stopping, E::RequestHalt, S::Halting),
    (S::Stopping, E::RequestAbort, S::Aborting),
    (S::Aborting, E::CleanupSucceeded, S::Failed),
    (S::Aborting, E::CleanupFailed, S::Broken),
    (S::Aborting, E::RequestHalt, S::Halting),
    (S::Halting, E::CleanupSucceeded, S::Halted),
    (S::Halting, E::CleanupFailed, S::Broken),
];

const TERMINAL: [S; 5] = [S::Done, S::Stopped, S::Halted, S::Failed, S::Broken];

fn expected_table() -> BTreeMap<(S, E), S> {
    let mut table = BTreeMap::new();
    for &(s, e, n) in EXPECTED {
        assert!(table.insert((s, e), n).is_none(), "duplicate entry ({s:?}, {e:?}) in the test's own table");
    }
    table
}

/// Shortest legal event path from `Idle` to every reachable state, over the test's table.
fn paths(table: &BTreeMap<(S, E), S>) -> BTreeMap<S, Vec<E>> {
    let mut out = BTreeMap::new();
    out.insert(S::Idle, Vec::new());
    let mut queue = VecDeque::from([S::Idle]);
    while let Some(s) = queue.pop_front() {
        for e in E::ALL {
            if let Some(&n) = table.get(&(s, e)) {
                if !out.contains_key(&n) {
                    let mut p = out[&s].clone();
                    p.push(e);
                    out.insert(n, p);
                    queue.push_back(n);
                }
            }
        }
    }
    out
}

fn machine_in(state: S, path: &[E]) -> StateMachine {
    let mut m = StateMachine::new();
    assert_eq!(m.state(), S::Idle);
    for (i, &e) in path.iter().enumerate() {
        m.apply(e).unwrap_or_else(|err| panic!("driving to {state:?} by {path:?}: step {i}: {err}"));
    }
    assert_eq!(m.state(), state, "path {path:?}");
    assert_eq!(m.history().len(), path.len());
    m
}

#[test]
fn every_state_event_pair_does_what_the_table_says_on_a_real_state_machine() {
    let table = expected_table();
    let paths = paths(&table);
    let mut checked = 0;
    for state in S::ALL {
        let path = paths.get(&state).unwrap_or_else(|| panic!("{state:?} is unreachable from idle"));
        for event in E::ALL {
            let mut m = machine_in(state, path);
            let before = m.history().len();
            match table.get(&(state, event)) {
                Some(&next) => {
                    assert_eq!(m.apply(event), Ok(next), "{state:?} --{event:?}-->");
                    assert_eq!(m.state(), next, "{state:?} --{event:?}-->");
                    assert_eq!(m.history().len(), before + 1);
                    assert_eq!(m.history().last(), Some(&(event, next)));
                }
                None => {
                    assert_eq!(
                        m.apply(event),
                        Err(IllegalTransition { state, event }),
                        "{state:?} --{event:?}--> should be illegal"
                    );
                    assert_eq!(m.state(), state, "an illegal {event:?} changed the state from {state:?}");
                    assert_eq!(m.history().len(), before, "an illegal event was recorded in the history");
                }
            }
            // The free function agrees with the machine.
            assert_eq!(vilcap::engine::next_state(state, event), table.get(&(state, event)).copied(), "{state:?} {event:?}");
            checked += 1;
        }
    }
    assert_eq!(checked, S::ALL.len() * E::ALL.len());
}

#[test]
fn every_state_is_reachable_and_every_terminal_state_is_a_sink() {
    let table = expected_table();
    let paths = paths(&table);
    let reachable: BTreeSet<S> = paths.keys().copied().collect();
    let all: BTreeSet<S> = S::ALL.into_iter().collect();
    assert_eq!(all.len(), 15, "EngineState::ALL has duplicates");
    assert_eq!(E::ALL.iter().collect::<BTreeSet<_>>().len(), 14, "EngineEvent::ALL has duplicates");
    assert_eq!(reachable, all, "states unreachable from idle");

    for state in S::ALL {
        assert_eq!(state.is_terminal(), TERMINAL.contains(&state), "is_terminal({state:?})");
        assert_eq!(
            state.is_cleaning_up(),
            matches!(state, S::Stopping | S::Aborting | S::Halting | S::Finishing),
            "is_cleaning_up({state:?})"
        );
    }
    for state in TERMINAL {
        // Reach it for real, then nothing moves it.
        let mut m = machine_in(state, &paths[&state]);
        for event in E::ALL {
            assert!(m.apply(event).is_err(), "terminal {state:?} accepted {event:?}");
            assert_eq!(m.state(), state);
        }
    }
    // Every non-terminal state after Idle can still reach a terminal state (no trap).
    for state in S::ALL.into_iter().filter(|s| !s.is_terminal()) {
        let mut seen = BTreeSet::from([state]);
        let mut queue = VecDeque::from([state]);
        let mut found = false;
        while let Some(s) = queue.pop_front() {
            if s.is_terminal() {
                found = true;
                break;
            }
            for e in E::ALL {
                if let Some(&n) = table.get(&(s, e)) {
                    if seen.insert(n) {
                        queue.push_back(n);
                    }
                }
            }
        }
        assert!(found, "no terminal state is reachable from {state:?}");
    }
    // Every cleanup state lands in a terminal state on CleanupSucceeded and in broken on CleanupFailed.
    for state in S::ALL.into_iter().filter(|s| s.is_cleaning_up()) {
        assert!(table[&(state, E::CleanupSucceeded)].is_terminal());
        assert_eq!(table[&(state, E::CleanupFailed)], S::Broken);
    }
}
