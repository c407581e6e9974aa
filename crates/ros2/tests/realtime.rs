//! Real-time scheduling as the node sets itself up: a priority outside SCHED_FIFO's range
//! refused by name; where the system permits it (root, CAP_SYS_NICE, an rtprio limit), the
//! thread runs under SCHED_FIFO at the priority asked and the threads it starts afterwards —
//! as RustDDS's, which receive the joint states — inherit it; where it does not, the refusal
//! says what to change and the thread is left as it was.

use neuromotor_ros2::realtime::{apply, current_fifo_priority, Realtime};

#[test]
fn a_priority_outside_sched_fifo_is_refused_by_name() {
    for p in [0, 100, -3] {
        let e = apply(&Realtime { priority: p, lock_memory: false }).unwrap_err().to_string();
        assert!(e.contains(&format!("priority {p}")) && e.contains("1–99"), "{e}");
    }
    assert_eq!(current_fifo_priority(), None, "nothing changed");
}

#[test]
fn sched_fifo_is_set_and_inherited_or_refused_with_its_remedy() {
    std::thread::spawn(|| {
        assert_eq!(current_fifo_priority(), None, "a test thread starts under time sharing");
        match apply(&Realtime { priority: 7, lock_memory: false }) {
            Ok(()) => {
                assert_eq!(current_fifo_priority(), Some(7));
                let child = std::thread::spawn(current_fifo_priority).join().unwrap();
                assert_eq!(child, Some(7), "a thread started afterwards inherits the policy");
            }
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("priority 7") && e.contains("CAP_SYS_NICE"), "{e}");
                assert_eq!(current_fifo_priority(), None);
            }
        }
    })
    .join()
    .unwrap();
}
