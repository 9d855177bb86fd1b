//! The perception trainer's epoch loop: each epoch visits every sample of a
//! dataset once in an order the trainer's seeded generator shuffles (the
//! previous epoch's order, shuffled again), in batches of the trainer's
//! size, then scores the held-out set if there is one.

use crate::dataset::DatasetReader;
use crate::trainer::PerceptionTrainer;
use crate::PerceptionError;
use rand::seq::SliceRandom;
use std::time::Instant;

/// What one epoch did.
#[derive(Debug, Clone, PartialEq)]
pub struct EpochReport {
    /// 1-based.
    pub epoch: usize,
    /// The trainer's updates so far.
    pub updates: u64,
    /// Images seen so far.
    pub images: usize,
    /// Since the loop began.
    pub seconds: f64,
    /// The mean of the epoch's batch losses.
    pub train_loss: f64,
    /// The mean squared error on the held-out set.
    pub test_loss: Option<f64>,
}

/// The epochs over `data`, scored on `test`.
pub struct EpochLoop<'a> {
    data: &'a DatasetReader,
    test: Option<&'a DatasetReader>,
    order: Vec<usize>,
    epoch: usize,
    start: Instant,
}

impl<'a> EpochLoop<'a> {
    /// Before the first epoch (the clock starts now).
    pub fn new(data: &'a DatasetReader, test: Option<&'a DatasetReader>) -> EpochLoop<'a> {
        EpochLoop { data, test, order: (0..data.len()).collect(), epoch: 0, start: Instant::now() }
    }

    /// Batches per epoch at `batch_size`.
    pub fn batches(&self, batch_size: usize) -> usize {
        self.data.len().div_ceil(batch_size.max(1))
    }

    /// Trains one epoch; `on_batch` runs after every update.
    pub fn run_epoch(&mut self, trainer: &mut PerceptionTrainer, on_batch: &mut dyn FnMut()) -> Result<EpochReport, PerceptionError> {
        let batch_size = trainer.batch_size();
        self.epoch += 1;
        self.order.shuffle(trainer.rng());
        let mut sum = 0.0f64;
        for chunk in self.order.chunks(batch_size) {
            let (x, y) = self.data.batch(chunk)?;
            sum += trainer.step(x, y, chunk.len())? as f64;
            on_batch();
        }
        let train_loss = sum / self.batches(batch_size) as f64;
        let test_loss = self.test.map(|t| test_loss(trainer, t)).transpose()?;
        Ok(EpochReport {
            epoch: self.epoch,
            updates: trainer.updates(),
            images: self.epoch * self.data.len(),
            seconds: self.start.elapsed().as_secs_f64(),
            train_loss,
            test_loss,
        })
    }
}

/// The trainer's mean squared error over every label of `data` (batches of 32).
pub fn test_loss(trainer: &PerceptionTrainer, data: &DatasetReader) -> Result<f64, PerceptionError> {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for chunk in (0..data.len()).collect::<Vec<_>>().chunks(32) {
        let (x, y) = data.batch(chunk)?;
        let p = trainer.predict(x, chunk.len());
        sum += p.iter().zip(&y).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>();
        n += y.len();
    }
    Ok(sum / n.max(1) as f64)
}
