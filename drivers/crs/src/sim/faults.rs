//! Faults the simulated controller can be made to show, now or when a
//! command has been executed a given number of times.

use std::time::Duration;

/// One fault.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// The e-stop: every joint stops dead, the arm goes limp, and (as
    /// configured) an error line is printed.
    EStop,
    /// From now on, drop each output byte with this probability.
    DropBytes(f64),
    /// From now on, flip a bit in each output byte with this probability.
    GarbleOutput(f64),
    /// From now on, flip a bit in each received byte with this probability.
    GarbleInput(f64),
    /// From now on, read but neither execute nor answer anything.
    Silence,
    /// Print this line unasked (with a fresh prompt) at the next idle moment.
    Unsolicited(String),
    /// From now on, hold every prompt back this long.
    SlowPrompt(Duration),
    /// Hold the next prompt only back this long (a reply late once).
    LatePromptOnce(Duration),
    /// Lose the calibration (as after a power cycle): `HOMED` N.
    NotHomed,
    /// End every byte fault, the silence and the slow prompt.
    Clear,
}

/// When a scheduled fault fires.
#[derive(Debug, Clone, PartialEq)]
pub struct Trigger {
    /// Command word, e.g. `MOVE`.
    pub word: String,
    /// Fires on the `nth` execution of that word (1-based)…
    pub nth: usize,
    /// …this long after it.
    pub delay: Duration,
}

impl Trigger {
    pub fn after(word: &str, nth: usize, delay: Duration) -> Self {
        Self {
            word: word.to_ascii_uppercase(),
            nth,
            delay,
        }
    }
}

/// The faults in force on the byte stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ByteFaults {
    pub drop_out: f64,
    pub garble_out: f64,
    pub garble_in: f64,
    pub silent: bool,
    pub prompt_delay: Duration,
    /// Added to the next prompt only.
    pub prompt_delay_once: Duration,
}

impl ByteFaults {
    /// How long the next prompt is held back; takes the one-off delay.
    pub fn take_prompt_delay(&mut self) -> Duration {
        self.prompt_delay + std::mem::take(&mut self.prompt_delay_once)
    }
}
