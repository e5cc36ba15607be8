//! The simulated controller's serial line: the thread that owns the pty
//! master, paces every byte at the configured baud rate in both directions
//! (a pty has no baud rate of its own; 8N1 is 10 bits a byte), and applies
//! the byte faults (drops, bit flips) on the way.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serialport::{SerialPort, TTYPort};

use super::machine::Machine;

/// Longest sleep while something is pending (motion, output, timers).
const BUSY_WAIT: Duration = Duration::from_millis(1);
/// Longest sleep while idle; input still wakes the loop at once.
const IDLE_WAIT: Duration = Duration::from_millis(10);

pub(super) fn lock(m: &Mutex<Machine>) -> std::sync::MutexGuard<'_, Machine> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn flip(rng: &mut Xoshiro256PlusPlus, b: u8) -> u8 {
    b ^ (1 << rng.random_range(0..7))
}

pub(super) fn run(
    mut port: TTYPort,
    machine: Arc<Mutex<Machine>>,
    stop: Arc<AtomicBool>,
    baud: u32,
    seed: u64,
) {
    // A real controller's timing does not suffer from this machine's load.
    let priority = crate::priority::raise_this_thread();
    tracing::debug!(?priority, "simulated controller's line thread");
    let byte_time = Duration::from_secs_f64(10.0 / f64::from(baud.max(1)));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut rx: VecDeque<(Instant, u8)> = VecDeque::new();
    let mut rx_clock = Instant::now();
    let mut tx: VecDeque<u8> = VecDeque::new();
    let mut tx_clock = Instant::now();
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        let active = lock(&machine).active(now);
        let mut wait = if active { BUSY_WAIT } else { IDLE_WAIT };
        if let Some(&(t, _)) = rx.front() {
            wait = wait.min(t.saturating_duration_since(now));
        }
        if !tx.is_empty() {
            wait = wait.min((tx_clock + byte_time).saturating_duration_since(now));
        }
        let _ = port.set_timeout(wait.max(Duration::from_micros(50)));
        match port.read(&mut buf) {
            Ok(n) => {
                let t = Instant::now();
                for &b in &buf[..n] {
                    rx_clock = rx_clock.max(t) + byte_time;
                    rx.push_back((rx_clock, b));
                }
            }
            Err(e) if e.kind() == ErrorKind::TimedOut => {}
            // No client has the slave open (or it hung up): wait for one.
            Err(_) => std::thread::sleep(IDLE_WAIT),
        }
        let now = Instant::now();
        {
            let mut m = lock(&machine);
            while let Some(&(t, b)) = rx.front() {
                if t > now {
                    break;
                }
                rx.pop_front();
                let b = if rng.random_bool(m.faults.garble_in.clamp(0.0, 1.0)) {
                    flip(&mut rng, b)
                } else {
                    b
                };
                m.on_byte(b, t);
            }
            m.tick(now);
            let out = m.take_output();
            if tx.is_empty() && !out.is_empty() {
                // The line was idle: the first byte starts now.
                tx_clock = tx_clock.max(now);
            }
            let (drop, garble) = (m.faults.drop_out, m.faults.garble_out);
            for b in out {
                if rng.random_bool(drop.clamp(0.0, 1.0)) {
                    continue;
                }
                tx.push_back(if rng.random_bool(garble.clamp(0.0, 1.0)) {
                    flip(&mut rng, b)
                } else {
                    b
                });
            }
        }
        if tx.is_empty() {
            continue;
        }
        // Bytes whose last bit has left the wire by now.
        let due = (now.saturating_duration_since(tx_clock).as_secs_f64() / byte_time.as_secs_f64())
            as usize;
        let due = due.min(tx.len());
        if due == 0 {
            continue;
        }
        let chunk: Vec<u8> = tx.drain(..due).collect();
        tx_clock += byte_time * due as u32;
        // Nobody reading (the pty buffer is full): the bytes are lost, as on a wire.
        let _ = port.write_all(&chunk);
    }
}
