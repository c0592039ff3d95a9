//! The Unitree remote controller as it arrives in `LowState_.wireless_remote[40]` (note §2.1;
//! sources `cpp_g1/joystick.h`, unitree_rl_gym `common/remote_controller.py`).
//!
//! Layout (little-endian): `head[2]` at 0, `u16 keys` at 2, `f32 lx` at 4, `rx` at 8, `ry` at 12,
//! `L2` (analog trigger) at 16, `ly` at 20, `idle[16]` at 24..40. Bits of `keys`, LSB first:
//! R1, L1, Start, Select, R2, L2, F1, F2, A, B, X, Y, Up, Right, Down, Left.
//!
//! [`EdgeDetector`] turns successive button words into held / pressed-this-tick sets; feed it
//! once per *new* valid `LowState`, so a press is reported exactly once.

use crate::hg::WIRELESS_REMOTE_LEN;

/// A set of remote buttons (the `keys` bitfield).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Buttons(pub u16);

impl Buttons {
    pub const NONE: Self = Self(0);
    pub const R1: Self = Self(1 << 0);
    pub const L1: Self = Self(1 << 1);
    pub const START: Self = Self(1 << 2);
    pub const SELECT: Self = Self(1 << 3);
    pub const R2: Self = Self(1 << 4);
    pub const L2: Self = Self(1 << 5);
    pub const F1: Self = Self(1 << 6);
    pub const F2: Self = Self(1 << 7);
    pub const A: Self = Self(1 << 8);
    pub const B: Self = Self(1 << 9);
    pub const X: Self = Self(1 << 10);
    pub const Y: Self = Self(1 << 11);
    pub const UP: Self = Self(1 << 12);
    pub const RIGHT: Self = Self(1 << 13);
    pub const DOWN: Self = Self(1 << 14);
    pub const LEFT: Self = Self(1 << 15);

    /// Union of two sets (`const` so that combos can be constants).
    pub const fn with(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }
    /// Whether every button of `other` is in `self`.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
    /// Whether any button of `other` is in `self`.
    pub const fn intersects(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }
}

impl std::ops::BitOr for Buttons {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        self.with(rhs)
    }
}

/// One decoded remote sample. Sticks are in [-1, 1] as the remote reports them (not re-scaled).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RemoteState {
    pub buttons: Buttons,
    /// Left stick x (right positive).
    pub lx: f32,
    /// Right stick x.
    pub rx: f32,
    /// Right stick y.
    pub ry: f32,
    /// Analog L2 trigger.
    pub l2: f32,
    /// Left stick y (forward positive).
    pub ly: f32,
}

impl RemoteState {
    /// Decodes the 40 `wireless_remote` bytes.
    pub fn decode(raw: &[u8; WIRELESS_REMOTE_LEN]) -> Self {
        let f = |o: usize| f32::from_le_bytes([raw[o], raw[o + 1], raw[o + 2], raw[o + 3]]);
        Self {
            buttons: Buttons(u16::from_le_bytes([raw[2], raw[3]])),
            lx: f(4),
            rx: f(8),
            ry: f(12),
            l2: f(16),
            ly: f(20),
        }
    }
    /// Encodes into the 40-byte layout (`head` and `idle` zero) — what a simulator or test sends.
    pub fn encode(&self) -> [u8; WIRELESS_REMOTE_LEN] {
        let mut b = [0u8; WIRELESS_REMOTE_LEN];
        b[2..4].copy_from_slice(&self.buttons.0.to_le_bytes());
        for (o, v) in [
            (4, self.lx),
            (8, self.rx),
            (12, self.ry),
            (16, self.l2),
            (20, self.ly),
        ] {
            b[o..o + 4].copy_from_slice(&v.to_le_bytes());
        }
        b
    }
}

/// Buttons held now and buttons that went down since the previous sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ButtonEdges {
    pub held: Buttons,
    pub pressed: Buttons,
}

impl ButtonEdges {
    /// A combo fires when all its buttons are held and at least one of them was pressed this
    /// sample (so L2 held, then B pressed, fires L2+B once).
    pub fn fired(&self, combo: Buttons) -> bool {
        self.held.contains(combo) && self.pressed.intersects(combo)
    }
}

/// Pressed-this-tick detection over successive button words.
#[derive(Debug, Clone, Copy, Default)]
pub struct EdgeDetector {
    prev: Buttons,
}

impl EdgeDetector {
    pub fn update(&mut self, now: Buttons) -> ButtonEdges {
        let pressed = Buttons(now.0 & !self.prev.0);
        self.prev = now;
        ButtonEdges { held: now, pressed }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_documented_layout() {
        let mut raw = [0u8; 40];
        raw[0] = 0x55; // head
        raw[2..4].copy_from_slice(&((1u16 << 2) | (1 << 8) | (1 << 15)).to_le_bytes());
        raw[4..8].copy_from_slice(&0.25f32.to_le_bytes());
        raw[8..12].copy_from_slice(&(-0.5f32).to_le_bytes());
        raw[12..16].copy_from_slice(&0.75f32.to_le_bytes());
        raw[16..20].copy_from_slice(&1.0f32.to_le_bytes());
        raw[20..24].copy_from_slice(&(-1.0f32).to_le_bytes());
        let r = RemoteState::decode(&raw);
        assert_eq!(r.buttons, Buttons::START | Buttons::A | Buttons::LEFT);
        assert_eq!(
            (r.lx, r.rx, r.ry, r.l2, r.ly),
            (0.25, -0.5, 0.75, 1.0, -1.0)
        );
        assert_eq!(RemoteState::decode(&r.encode()), r);
    }

    #[test]
    fn bit_order_is_r1_l1_start_select_r2_l2_f1_f2_a_b_x_y_up_right_down_left() {
        let order = [
            Buttons::R1,
            Buttons::L1,
            Buttons::START,
            Buttons::SELECT,
            Buttons::R2,
            Buttons::L2,
            Buttons::F1,
            Buttons::F2,
            Buttons::A,
            Buttons::B,
            Buttons::X,
            Buttons::Y,
            Buttons::UP,
            Buttons::RIGHT,
            Buttons::DOWN,
            Buttons::LEFT,
        ];
        for (bit, b) in order.iter().enumerate() {
            assert_eq!(b.0, 1 << bit);
        }
    }

    #[test]
    fn edges_fire_once_per_press() {
        let mut d = EdgeDetector::default();
        let e = d.update(Buttons::A);
        assert!(e.fired(Buttons::A));
        let e = d.update(Buttons::A);
        assert!(!e.fired(Buttons::A), "held, not pressed again");
        let e = d.update(Buttons::NONE);
        assert_eq!(e, ButtonEdges::default());
        assert!(d.update(Buttons::A).fired(Buttons::A));
        // Combo: L2 held first, then B.
        let mut d = EdgeDetector::default();
        assert!(!d.update(Buttons::L2).fired(Buttons::L2 | Buttons::B));
        assert!(d
            .update(Buttons::L2 | Buttons::B)
            .fired(Buttons::L2 | Buttons::B));
        assert!(!d
            .update(Buttons::L2 | Buttons::B)
            .fired(Buttons::L2 | Buttons::B));
        // B alone does not fire L2+B.
        let mut d = EdgeDetector::default();
        assert!(!d.update(Buttons::B).fired(Buttons::L2 | Buttons::B));
    }
}
