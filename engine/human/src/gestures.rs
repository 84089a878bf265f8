//! Gestures (Myo armband, about 10 Hz) as events. The decoder only turns the sensor's stream of pose
//! names into edge events; what a gesture means is decided by the task tree, never here.
//!
//! Rules: a name repeated by the sensor while the gesture is held is one event (an event is emitted
//! when the recognised gesture changes); `rest` is a gesture too, so the same gesture after a rest is
//! a new event; an unknown name is ignored and counted; a sample whose stamp is older than the last
//! accepted one is ignored and counted.

use std::fmt;

/// The gestures a Myo armband recognises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Gesture {
    /// No gesture held.
    Rest,
    /// Two quick taps of thumb and middle finger (MOCA-MAN: call the robot).
    DoubleTap,
    /// Wrist flexed inwards (MOCA-MAN: arm priority).
    WaveIn,
    /// Wrist extended outwards (MOCA-MAN: base priority).
    WaveOut,
    /// Closed fist (MOCA-MAN: close or open the hand).
    Fist,
    /// Fingers spread (unused by the paper's tasks).
    FingersSpread,
}

impl Gesture {
    /// Every gesture, in a fixed order.
    pub const ALL: [Gesture; 6] = [
        Gesture::Rest,
        Gesture::DoubleTap,
        Gesture::WaveIn,
        Gesture::WaveOut,
        Gesture::Fist,
        Gesture::FingersSpread,
    ];

    /// The canonical name used in task files and recordings (`snake_case`).
    pub fn name(self) -> &'static str {
        match self {
            Gesture::Rest => "rest",
            Gesture::DoubleTap => "double_tap",
            Gesture::WaveIn => "wave_in",
            Gesture::WaveOut => "wave_out",
            Gesture::Fist => "fist",
            Gesture::FingersSpread => "fingers_spread",
        }
    }

    /// Parse a canonical name or the Myo SDK's (`doubleTap`, `waveIn`, `waveOut`, `fist`,
    /// `fingersSpread`, `rest`). Case-sensitive on purpose: drivers publish fixed spellings.
    pub fn parse(name: &str) -> Option<Gesture> {
        Some(match name {
            "rest" => Gesture::Rest,
            "double_tap" | "doubleTap" => Gesture::DoubleTap,
            "wave_in" | "waveIn" => Gesture::WaveIn,
            "wave_out" | "waveOut" => Gesture::WaveOut,
            "fist" => Gesture::Fist,
            "fingers_spread" | "fingersSpread" => Gesture::FingersSpread,
            _ => return None,
        })
    }
}

impl fmt::Display for Gesture {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A recognised gesture onset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GestureEvent {
    /// The gesture that started.
    pub gesture: Gesture,
    /// Its sample's stamp (ns).
    pub stamp_ns: u64,
}

/// Turns gesture samples into events.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct GestureDecoder {
    current: Option<Gesture>,
    last_stamp_ns: Option<u64>,
    unknown: u64,
    out_of_order: u64,
}

impl GestureDecoder {
    /// A decoder that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feed one sample: the sensor's pose name and its stamp (ns). An event when a gesture starts.
    pub fn push(&mut self, name: &str, stamp_ns: u64) -> Option<GestureEvent> {
        let Some(gesture) = Gesture::parse(name) else {
            self.unknown += 1;
            return None;
        };
        self.push_gesture(gesture, stamp_ns)
    }

    /// Feed one already-parsed sample.
    pub fn push_gesture(&mut self, gesture: Gesture, stamp_ns: u64) -> Option<GestureEvent> {
        if self.last_stamp_ns.is_some_and(|last| stamp_ns < last) {
            self.out_of_order += 1;
            return None;
        }
        self.last_stamp_ns = Some(stamp_ns);
        if self.current == Some(gesture) {
            return None;
        }
        self.current = Some(gesture);
        Some(GestureEvent { gesture, stamp_ns })
    }

    /// How many samples had an unknown name (each was ignored).
    pub fn unknown_count(&self) -> u64 {
        self.unknown
    }

    /// How many samples were older than the last accepted one (each was ignored).
    pub fn out_of_order_count(&self) -> u64 {
        self.out_of_order
    }

    /// The gesture currently held, if any sample was accepted.
    pub fn current(&self) -> Option<Gesture> {
        self.current
    }
}
