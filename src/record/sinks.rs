//! Where a run's samples go while it runs: the online metrics and summary facts (always), the
//! CSV stream and the in-memory [`Trace`] (each when asked for). The loop hands every sample to
//! [`Sinks::push`]; memory stays flat unless a trace is kept.

use super::metrics::OnlineMetrics;
use super::summary::RunFacts;
use super::{Columns, CsvStream, RecordError, RunStatus, Sample, Summary, Trace};
use std::path::PathBuf;

/// See the module documentation.
pub struct Sinks {
    robot: String,
    plant: String,
    joints: Vec<String>,
    metrics: OnlineMetrics,
    /// Fixed by the first sample; every later one must fit.
    columns: Option<Columns>,
    csv_path: Option<PathBuf>,
    csv: Option<CsvStream>,
    trace: Option<Trace>,
    first_t: Option<f64>,
    steps: usize,
}

impl Sinks {
    /// Sinks for a run of `robot` with `joints` on `plant`, planned to end at `t_end` with the
    /// joint reference `r_end` (what the metrics measure against; see [`OnlineMetrics`]). `csv`:
    /// stream the samples to this file; `keep_trace`: keep them all in memory too.
    pub fn new(
        robot: &str,
        plant: &str,
        joints: Vec<String>,
        (t_end, r_end): (f64, &[f64]),
        csv: Option<PathBuf>,
        keep_trace: bool,
    ) -> Self {
        Self {
            robot: robot.to_string(),
            plant: plant.to_string(),
            metrics: OnlineMetrics::new(t_end, r_end),
            trace: keep_trace.then(|| Trace::new(robot, plant, joints.clone())),
            joints,
            columns: None,
            csv_path: csv,
            csv: None,
            first_t: None,
            steps: 0,
        }
    }

    /// Makes room in the trace, if one is kept, for `samples` samples (the caller has checked
    /// that they fit in memory), so that it does not grow by doubling during the run.
    pub fn reserve(&mut self, samples: usize) {
        if let Some(trace) = &mut self.trace {
            trace.samples.reserve_exact(samples);
        }
    }

    /// Takes one sample. Allocates nothing after the first, unless a trace is kept.
    pub fn push(&mut self, sample: &Sample) -> Result<(), RecordError> {
        match &self.columns {
            Some(columns) => columns.check(sample)?,
            None => {
                let columns = Columns::of_sample(self.joints.len(), sample);
                columns.check(sample)?;
                if let Some(path) = &self.csv_path {
                    self.csv = Some(CsvStream::create(path, columns.clone())?);
                }
                self.columns = Some(columns);
            }
        }
        if let Some(csv) = &mut self.csv {
            csv.write(sample)?;
        }
        if let Some(trace) = &mut self.trace {
            trace.push(sample.clone())?;
        }
        self.metrics.push(sample);
        self.first_t.get_or_insert(sample.t);
        self.steps += 1;
        Ok(())
    }

    /// Closes the sinks: commits the CSV and returns the summary (with an empty `extra`) and the
    /// trace if one was kept. `last` is the last sample pushed (None if none was).
    pub fn finish(
        mut self,
        last: Option<&Sample>,
        status: RunStatus,
    ) -> Result<(Summary, Option<Trace>), RecordError> {
        if let Some(csv) = self.csv.take() {
            csv.finish()?;
        }
        let span = match (self.first_t, last) {
            (Some(t0), Some(s)) => Some((t0, s)),
            _ => None,
        };
        let summary = Summary::of_run(
            RunFacts {
                robot: &self.robot,
                plant: &self.plant,
                joints: &self.joints,
                status: &status,
            },
            span,
            self.steps,
            self.metrics.finish(),
        );
        if let Some(trace) = &mut self.trace {
            trace.status = status;
        }
        Ok((summary, self.trace))
    }
}
