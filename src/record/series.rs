//! The grouped scalar series of a rerun recording: one entity per group (`plots/q`, `plots/ee`,
//! ...), one line per joint or axis, named after it, and the time-series views that show them.

use super::blueprint::PlotView;
use super::Sample;
use re_sdk_types::{archetypes, components};

/// Names of the extras that carry a Cartesian (end-effector) reference: the run records them
/// when the reference is Cartesian, and the recorder plots them with the ee position.
pub const EE_REF_NAMES: [&str; 3] = ["x_ref", "y_ref", "z_ref"];

/// The prefix of the energy audit's columns, plotted as `plots/energy`.
const ENERGY_PREFIX: &str = "energy_";

/// Line colours, one per joint (cycled), chosen to stay apart on the viewer's dark background.
const PALETTE: [[u8; 3]; 8] = [
    [86, 180, 233],
    [230, 159, 0],
    [0, 158, 115],
    [240, 228, 66],
    [204, 121, 167],
    [213, 94, 0],
    [0, 114, 178],
    [200, 200, 200],
];
/// x, y, z, magnitude.
const AXIS_COLORS: [[u8; 3]; 4] = [
    [230, 60, 60],
    [60, 200, 60],
    [70, 130, 255],
    [235, 235, 235],
];

/// Where a group's values come from in a [`Sample`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    Q,
    QRef,
    Qd,
    Tau,
    /// Components and magnitude.
    Force,
    ForceFiltered,
    Ee,
    /// Extras at these indices, in order.
    Extras {
        first: usize,
        count: usize,
    },
}

/// One entity of lines.
#[derive(Debug, Clone)]
pub struct Group {
    /// Entity path under the recording root, e.g. `plots/q`.
    pub path: String,
    /// Legend names, one per line.
    pub names: Vec<String>,
    colors: Vec<[u8; 3]>,
    width: f32,
    source: Source,
}

impl Group {
    /// Number of lines (values per step).
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True if the group has no lines.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The static look of the group's lines (names, colours, widths).
    pub fn style(&self) -> archetypes::SeriesLines {
        archetypes::SeriesLines::new()
            .with_names(self.names.iter().cloned())
            .with_colors(
                self.colors
                    .iter()
                    .map(|c| components::Color::from_rgb(c[0], c[1], c[2])),
            )
            .with_widths(std::iter::repeat_n(self.width, self.len()))
    }

    /// Appends this group's values of `s` to `out`.
    pub fn values_into(&self, s: &Sample, out: &mut Vec<f64>) {
        match self.source {
            Source::Q => out.extend_from_slice(&s.q),
            Source::QRef => out.extend_from_slice(&s.q_ref),
            Source::Qd => out.extend_from_slice(&s.qd),
            Source::Tau => out.extend_from_slice(&s.tau),
            Source::Force => {
                out.extend(s.force.iter());
                out.push(s.force.norm());
            }
            Source::ForceFiltered => {
                let f = s.force_filtered.unwrap_or_default();
                out.extend(f.iter());
                out.push(f.norm());
            }
            Source::Ee => out.extend(s.ee.iter()),
            Source::Extras { first, count } => {
                out.extend(s.extras[first..first + count].iter().map(|(_, v)| *v))
            }
        }
    }
}

fn joint_group(path: &str, joints: &[String], suffix: &str, width: f32, source: Source) -> Group {
    Group {
        path: path.to_string(),
        names: joints.iter().map(|j| format!("{j}{suffix}")).collect(),
        colors: (0..joints.len())
            .map(|i| PALETTE[i % PALETTE.len()])
            .collect(),
        width,
        source,
    }
}

fn axis_group(path: &str, names: &[&str], width: f32, source: Source) -> Group {
    Group {
        path: path.to_string(),
        names: names.iter().map(|n| n.to_string()).collect(),
        colors: AXIS_COLORS[..names.len()].to_vec(),
        width,
        source,
    }
}

/// The groups of a run, fixed by its first sample; `ghost` names a second robot whose joint
/// traces join the same views (see [`ghost_groups`]).
#[derive(Debug, Clone)]
pub struct SeriesLayout {
    /// The line groups, in the order they are logged.
    pub groups: Vec<Group>,
    /// Extras, checked against every later sample.
    pub extra_names: Vec<String>,
    /// Whether the samples carry the controller's filtered force (checked against every later
    /// sample).
    pub filtered_force: bool,
    /// Number of joints of every sample's vectors.
    pub dof: usize,
}

const THICK: f32 = 2.0;
const THIN: f32 = 1.0;

impl SeriesLayout {
    /// The groups for samples shaped like `first`, with `joints` naming the joints (numbers
    /// stand in for missing names). A joint reference that is NaN throughout the first sample
    /// (a Cartesian task) gets no group.
    pub fn of_sample(first: &Sample, joints: &[String]) -> Self {
        let n = first.q.len();
        let joints: Vec<String> = (0..n)
            .map(|i| joints.get(i).cloned().unwrap_or_else(|| format!("q{i}")))
            .collect();
        let mut groups = vec![joint_group("plots/q", &joints, "", THICK, Source::Q)];
        if first.q_ref.iter().any(|v| !v.is_nan()) {
            groups.push(joint_group(
                "plots/q_ref",
                &joints,
                " ref",
                THIN,
                Source::QRef,
            ));
        }
        groups.push(joint_group("plots/qd", &joints, "", THICK, Source::Qd));
        groups.push(joint_group("plots/tau", &joints, "", THICK, Source::Tau));
        groups.push(axis_group(
            "plots/force",
            &["Fx", "Fy", "Fz", "|F|"],
            THICK,
            Source::Force,
        ));
        if first.force_filtered.is_some() {
            groups.push(axis_group(
                "plots/force_filtered",
                &["Fx filtered", "Fy filtered", "Fz filtered", "|F| filtered"],
                THIN,
                Source::ForceFiltered,
            ));
        }
        groups.push(axis_group("plots/ee", &["x", "y", "z"], THICK, Source::Ee));
        // Extras: the Cartesian reference (when it is there, as the last three) and the
        // controller's signals before it.
        let names: Vec<&str> = first.extras.iter().map(|(n, _)| n.as_str()).collect();
        let has_ee_ref = names.len() >= 3 && names[names.len() - 3..] == EE_REF_NAMES;
        let n_signals = names.len() - if has_ee_ref { 3 } else { 0 };
        if has_ee_ref {
            groups.push(axis_group(
                "plots/ee_ref",
                &["x ref", "y ref", "z ref"],
                THIN,
                Source::Extras {
                    first: n_signals,
                    count: 3,
                },
            ));
        }
        // The energy audit's columns (`energy_*`, one block, the last before the Cartesian
        // reference) are a group of their own.
        let energy_first = names[..n_signals]
            .iter()
            .position(|n| n.starts_with(ENERGY_PREFIX))
            .unwrap_or(n_signals);
        let n_energy = names[energy_first..n_signals]
            .iter()
            .take_while(|n| n.starts_with(ENERGY_PREFIX))
            .count();
        let n_signals = energy_first;
        if n_signals > 0 {
            let signals: Vec<String> = names[..n_signals].iter().map(|s| s.to_string()).collect();
            groups.push(joint_group(
                "plots/signals",
                &signals,
                "",
                THICK,
                Source::Extras {
                    first: 0,
                    count: n_signals,
                },
            ));
        }
        if n_energy > 0 {
            let lines: Vec<String> = names[energy_first..energy_first + n_energy]
                .iter()
                .map(|s| s.trim_start_matches(ENERGY_PREFIX).to_string())
                .collect();
            groups.push(joint_group(
                "plots/energy",
                &lines,
                "",
                THICK,
                Source::Extras {
                    first: energy_first,
                    count: n_energy,
                },
            ));
        }
        Self {
            groups,
            extra_names: names.iter().map(|s| s.to_string()).collect(),
            filtered_force: first.force_filtered.is_some(),
            dof: n,
        }
    }

    /// Whether `s` has the first sample's shape.
    pub fn fits(&self, s: &Sample) -> bool {
        [&s.q, &s.qd, &s.q_ref, &s.tau]
            .iter()
            .all(|v| v.len() == self.dof)
            && s.force_filtered.is_some() == self.filtered_force
            && s.extras.len() == self.extra_names.len()
            && s.extras
                .iter()
                .zip(&self.extra_names)
                .all(|((a, _), b)| a == b)
    }
}

/// The joint groups of a ghost robot `label` (its q, qd and tau, thin lines in the joints'
/// colours), for [`views`].
pub fn ghost_groups(label: &str, joints: &[String]) -> Vec<Group> {
    [("q", Source::Q), ("qd", Source::Qd), ("tau", Source::Tau)]
        .into_iter()
        .map(|(g, source)| {
            joint_group(
                &format!("plots/{g}_{label}"),
                joints,
                &format!(" ({label})"),
                THIN,
                source,
            )
        })
        .collect()
}

/// The time-series views for `groups` (those of a run and of ghosts): one per kind of signal.
pub fn views(groups: &[Group]) -> Vec<PlotView> {
    let with = |title: &str, pick: &dyn Fn(&str) -> bool| PlotView {
        title: title.to_string(),
        entities: groups
            .iter()
            .map(|g| g.path.clone())
            .filter(|p| pick(p.trim_start_matches("plots/")))
            .collect(),
    };
    let joint = |base: &'static str| {
        move |p: &str| p == base || p.strip_prefix(base).is_some_and(|r| r.starts_with('_'))
    };
    let q = joint("q");
    vec![
        with("joint positions, rad or m (thin: reference)", &q),
        with("joint velocities, rad/s or m/s", &joint("qd")),
        with("joint torques, N m or N", &joint("tau")),
        with("contact force on the robot, N (thin: filtered)", &|p| {
            p.starts_with("force")
        }),
        with("end-effector position, m (thin: reference)", &|p| {
            p == "ee" || p == "ee_ref"
        }),
        with("controller signals", &|p| p == "signals"),
        with("energy audit, J", &|p| p == "energy"),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn groups_name_joints_and_split_signals_from_the_cartesian_reference() {
        let mut s = Sample::zeros(0.0, 2);
        s.q_ref.fill(f64::NAN);
        s.force = Vector3::new(3.0, 0.0, 4.0);
        s.extras = vec![
            ("m_hat".into(), 1.5),
            ("x_ref".into(), 0.1),
            ("y_ref".into(), 0.2),
            ("z_ref".into(), 0.3),
        ];
        let layout = SeriesLayout::of_sample(&s, &["shoulder".into(), "elbow".into()]);
        let paths: Vec<&str> = layout.groups.iter().map(|g| g.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "plots/q",
                "plots/qd",
                "plots/tau",
                "plots/force",
                "plots/ee",
                "plots/ee_ref",
                "plots/signals"
            ]
        );
        assert_eq!(layout.groups[0].names, ["shoulder", "elbow"]);
        let mut v = Vec::new();
        layout.groups[3].values_into(&s, &mut v);
        assert_eq!(v, [3.0, 0.0, 4.0, 5.0]); // components, then the exact magnitude
        v.clear();
        layout.groups[5].values_into(&s, &mut v);
        assert_eq!(v, [0.1, 0.2, 0.3]);
        let views = views(&layout.groups);
        assert_eq!(views[0].entities, ["plots/q"]);
        assert_eq!(views[5].entities, ["plots/signals"]);
        assert!(views[6].entities.is_empty());
        let ghost = ghost_groups("analytic", &["shoulder".into()]);
        let all: Vec<Group> = layout.groups.iter().chain(&ghost).cloned().collect();
        let views = super::views(&all);
        assert_eq!(views[0].entities, ["plots/q", "plots/q_analytic"]);
        assert_eq!(views[1].entities, ["plots/qd", "plots/qd_analytic"]);
    }

    #[test]
    fn the_energy_columns_are_a_group_of_their_own() {
        let mut s = Sample::zeros(0.0, 1);
        s.extras = vec![
            ("m_hat".into(), 1.5),
            ("energy_kinetic".into(), 2.0),
            ("energy_residual".into(), 1e-12),
            ("x_ref".into(), 0.1),
            ("y_ref".into(), 0.2),
            ("z_ref".into(), 0.3),
        ];
        let layout = SeriesLayout::of_sample(&s, &["j".into()]);
        let find = |p: &str| layout.groups.iter().find(|g| g.path == p).unwrap();
        assert_eq!(find("plots/signals").names, ["m_hat"]);
        let energy = find("plots/energy");
        assert_eq!(energy.names, ["kinetic", "residual"]);
        let mut v = Vec::new();
        energy.values_into(&s, &mut v);
        assert_eq!(v, [2.0, 1e-12]);
        assert_eq!(views(&layout.groups)[6].entities, ["plots/energy"]);
    }
}
