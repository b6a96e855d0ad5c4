//! Input errors with a structured location.
//!
//! A constructor or `validate()` of the core reports a [`FieldError`]: the field (key) that is
//! wrong, optionally the item inside the input it belongs to (a finger, a joint, a contact, a
//! pose), and what is wrong. The batch services add which input of the call it came from
//! ([`Input`]), giving an [`InputError`]; the front end turns the location into file, row or line
//! and key. No position is ever baked into the message text.

use std::fmt;

/// An item inside one input: finger 2, joint 3 of finger 2, contact 5, ... (1-based numbers, as
/// the user writes them in hand files and contact lists; contacts and rows are 0-based).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Item {
    Finger(usize),
    Joint {
        finger: usize,
        joint: usize,
    },
    Contact(usize),
    Entry(usize),
    /// a named element of a URDF file: ("joint" or "link", its name)
    Named(&'static str, String),
}

impl fmt::Display for Item {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Item::Finger(k) => write!(f, "finger {}", k),
            Item::Joint { finger, joint } => write!(f, "finger {} joint {}", finger, joint),
            Item::Contact(k) => write!(f, "contact {}", k),
            Item::Entry(k) => write!(f, "entry {}", k),
            Item::Named(kind, name) => write!(f, "{} '{}'", kind, name),
        }
    }
}

/// A wrong field of one input.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    pub field: String,
    pub item: Option<Item>,
    pub message: String,
}

impl FieldError {
    pub fn new(field: &str, message: impl Into<String>) -> Self {
        FieldError { field: field.to_string(), item: None, message: message.into() }
    }

    /// The same error, located at `item` of its input.
    pub fn at(mut self, item: Item) -> Self {
        self.item = Some(item);
        self
    }

    /// Attach the input of the call it belongs to.
    pub fn of(self, input: Input) -> InputError {
        InputError { input, error: self }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(item) = &self.item {
            write!(f, "{}: ", item)?;
        }
        write!(f, "field '{}': {}", self.field, self.message)
    }
}

impl std::error::Error for FieldError {}

/// Which input of a call: the k-th grasp or object (0-based, in call order), the hand, the
/// closing options, the variation options, the pose centres or the scoring options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    Grasp(usize),
    Object(usize),
    Hand,
    Closing,
    Variation,
    Noise,
    Centers,
    Options,
}

impl Input {
    /// The input's kind, as the front end names it.
    pub fn kind(&self) -> &'static str {
        match self {
            Input::Grasp(_) => "grasp",
            Input::Object(_) => "object",
            Input::Hand => "hand",
            Input::Closing => "closing",
            Input::Variation => "variation",
            Input::Noise => "noise",
            Input::Centers => "centers",
            Input::Options => "options",
        }
    }

    /// The index of a grasp or object input.
    pub fn index(&self) -> Option<usize> {
        match self {
            Input::Grasp(k) | Input::Object(k) => Some(*k),
            _ => None,
        }
    }
}

/// A [`FieldError`] of a given input of a call.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    pub input: Input,
    pub error: FieldError,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.input.index() {
            Some(k) => write!(f, "{} {}: {}", self.input.kind(), k, self.error),
            None => write!(f, "{}: {}", self.input.kind(), self.error),
        }
    }
}

impl std::error::Error for InputError {}

/// The message of a caught panic payload (the text of an internal error).
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_else(|| "unknown panic".into())
}
