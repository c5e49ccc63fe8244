//! Train-to-train communication: the leader's plan to every follower, and each follower's nominal
//! trajectory to its successor. Messages can be lost (at random, seeded), delayed by whole steps,
//! or dropped during blackouts (scenario `[faults]`). A receiver keeps the last message it got.

use crate::scenario::FaultSettings;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// A message with the step it was sent at.
#[derive(Debug, Clone)]
pub struct Stamped<T> {
    pub sent_step: usize,
    pub payload: T,
}

/// One directed link.
#[derive(Debug, Clone)]
pub struct Link<T> {
    in_flight: VecDeque<(usize, Stamped<T>)>,
    last: Option<Stamped<T>>,
    pub sent: u64,
    pub lost: u64,
}

impl<T: Clone> Default for Link<T> {
    fn default() -> Self {
        Link {
            in_flight: VecDeque::new(),
            last: None,
            sent: 0,
            lost: 0,
        }
    }
}

impl<T: Clone> Link<T> {
    /// The latest message delivered by `step`.
    pub fn receive(&mut self, step: usize) -> Option<&Stamped<T>> {
        while let Some((due, _)) = self.in_flight.front() {
            if *due > step {
                break;
            }
            let (_, msg) = self.in_flight.pop_front().expect("front exists");
            if self
                .last
                .as_ref()
                .is_none_or(|l| l.sent_step <= msg.sent_step)
            {
                self.last = Some(msg);
            }
        }
        self.last.as_ref()
    }
}

/// Decides the fate of each message.
pub struct Network {
    faults: FaultSettings,
    delta_s: f64,
    rng: ChaCha8Rng,
}

impl Network {
    pub fn new(faults: &FaultSettings, delta_s: f64, seed: u64) -> Self {
        Network {
            faults: faults.clone(),
            delta_s,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    pub fn in_blackout(&self, step: usize) -> bool {
        let t = step as f64 * self.delta_s;
        self.faults
            .blackouts_s
            .iter()
            .any(|&(s, d)| t >= s && t < s + d)
    }

    /// Sends `payload` at `step` on `link`, to arrive `min_delay` steps later plus the configured
    /// delay, unless lost or in a blackout.
    pub fn send<T: Clone>(
        &mut self,
        link: &mut Link<T>,
        step: usize,
        min_delay: usize,
        payload: T,
    ) {
        link.sent += 1;
        // Always draw, so that the loss pattern does not depend on blackouts.
        let r: f64 = self.rng.random_range(0.0..1.0);
        if self.in_blackout(step) || r < self.faults.message_loss_rate {
            link.lost += 1;
            return;
        }
        let due = step + min_delay + self.faults.message_delay_steps as usize;
        link.in_flight.push_back((
            due,
            Stamped {
                sent_step: step,
                payload,
            },
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_loss_and_blackout() {
        let mut f = FaultSettings {
            message_delay_steps: 2,
            blackouts_s: vec![(5.0, 1.0)],
            ..FaultSettings::default()
        };
        let mut net = Network::new(&f, 0.5, 7);
        let mut link: Link<u32> = Link::default();
        net.send(&mut link, 0, 0, 10);
        assert!(link.receive(1).is_none());
        assert_eq!(link.receive(2).unwrap().payload, 10);
        net.send(&mut link, 10, 0, 11); // t = 5 s: blackout
        assert_eq!(link.receive(20).unwrap().payload, 10);
        assert_eq!(link.lost, 1);
        f.message_loss_rate = 1.0;
        f.blackouts_s.clear();
        let mut net = Network::new(&f, 0.5, 7);
        net.send(&mut link, 30, 0, 12);
        assert_eq!(link.receive(40).unwrap().payload, 10);
    }
}
