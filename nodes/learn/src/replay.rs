//! The replay buffer of off-policy reinforcement learning (DDPG): a ring of
//! (s, a, r, s', done) transitions, oldest overwritten, with seeded uniform
//! minibatch sampling.

use rand::Rng;

/// Flat storage of transitions.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    state_len: usize,
    action_len: usize,
    capacity: usize,
    next: usize,
    len: usize,
    states: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_states: Vec<f32>,
    dones: Vec<f32>,
}

/// A minibatch, row-major.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Batch {
    /// States, row-major [n, state length].
    pub states: Vec<f32>,
    /// Actions, row-major [n, action length].
    pub actions: Vec<f32>,
    /// Rewards, one per transition.
    pub rewards: Vec<f32>,
    /// Next states, row-major [n, state length].
    pub next_states: Vec<f32>,
    /// 1 where s' is terminal (no bootstrap), else 0.
    pub dones: Vec<f32>,
}

impl Batch {
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions (at least one).
    pub fn new(state_len: usize, action_len: usize, capacity: usize) -> ReplayBuffer {
        let capacity = capacity.max(1);
        ReplayBuffer {
            state_len,
            action_len,
            capacity,
            next: 0,
            len: 0,
            states: vec![0.0; capacity * state_len],
            actions: vec![0.0; capacity * action_len],
            rewards: vec![0.0; capacity],
            next_states: vec![0.0; capacity * state_len],
            dones: vec![0.0; capacity],
        }
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one transition; returns false (and stores nothing) for wrong
    /// widths or non-finite values.
    pub fn push(&mut self, state: &[f32], action: &[f32], reward: f32, next_state: &[f32], done: bool) -> bool {
        if state.len() != self.state_len || next_state.len() != self.state_len || action.len() != self.action_len {
            return false;
        }
        if !state.iter().chain(action).chain(next_state).chain(std::iter::once(&reward)).all(|v| v.is_finite()) {
            return false;
        }
        let i = self.next;
        self.states[i * self.state_len..(i + 1) * self.state_len].copy_from_slice(state);
        self.actions[i * self.action_len..(i + 1) * self.action_len].copy_from_slice(action);
        self.rewards[i] = reward;
        self.next_states[i * self.state_len..(i + 1) * self.state_len].copy_from_slice(next_state);
        self.dones[i] = if done { 1.0 } else { 0.0 };
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        true
    }

    /// `size` transitions drawn uniformly with replacement (empty when the buffer is).
    pub fn sample(&self, size: usize, rng: &mut impl Rng) -> Batch {
        let mut b = Batch::default();
        if self.len == 0 {
            return b;
        }
        for _ in 0..size {
            let i = rng.random_range(0..self.len);
            b.states.extend_from_slice(&self.states[i * self.state_len..(i + 1) * self.state_len]);
            b.actions.extend_from_slice(&self.actions[i * self.action_len..(i + 1) * self.action_len]);
            b.rewards.push(self.rewards[i]);
            b.next_states.extend_from_slice(&self.next_states[i * self.state_len..(i + 1) * self.state_len]);
            b.dones.push(self.dones[i]);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn ring_overwrites_the_oldest_and_rejects_bad_rows() {
        let mut b = ReplayBuffer::new(1, 1, 3);
        for k in 0..5 {
            assert!(b.push(&[k as f32], &[0.0], k as f32, &[k as f32 + 1.0], k == 4));
        }
        assert_eq!(b.len(), 3);
        assert!(!b.push(&[f32::NAN], &[0.0], 0.0, &[0.0], false));
        assert!(!b.push(&[0.0, 1.0], &[0.0], 0.0, &[0.0], false));
        let s = b.sample(200, &mut ChaCha8Rng::seed_from_u64(0));
        assert_eq!(s.len(), 200);
        // Only transitions 2, 3, 4 remain, each consistent across its fields.
        for i in 0..s.len() {
            assert!((2.0..=4.0).contains(&s.states[i]));
            assert_eq!(s.rewards[i], s.states[i]);
            assert_eq!(s.next_states[i], s.states[i] + 1.0);
            assert_eq!(s.dones[i], if s.states[i] == 4.0 { 1.0 } else { 0.0 });
        }
    }
}
