//! The viewer layout sent with every recording (rerun's blueprint): the 3D world large on the
//! left with the scene's text under it, and on the right one time-series view per kind of signal,
//! stacked so that they share the time axis.

use re_sdk::blueprint::components::{PanelState, PlayState};
use re_sdk::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView,
    TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

/// Entity of the scene's name and description (a Markdown text document).
pub const SCENE_TEXT: &str = "scene";

/// One time-series view: its title and the series entities it shows (each a group of lines).
#[derive(Debug, Clone, PartialEq)]
pub struct PlotView {
    /// Title of the view.
    pub title: String,
    /// Entity paths of the series it shows.
    pub entities: Vec<String>,
}

/// The layout for a recording whose 3D data lives under `world` and whose plots are `plots`
/// (views with no entity are left out), on the timeline `timeline`.
pub fn layout(plots: &[PlotView], timeline: &str) -> Blueprint {
    let world = Spatial3DView::new("world").with_origin("/world");
    let text = TextDocumentView::new("scene")
        .with_origin(format!("/{SCENE_TEXT}"))
        .with_contents(["$origin"]);
    let left = Vertical::new([world.into(), text.into()]).with_row_shares([5.0, 1.0]);
    let views: Vec<ContainerLike> = plots
        .iter()
        .filter(|v| !v.entities.is_empty())
        .map(|v| {
            // Exact entities (no `/**`): a group's lines are its instances, not children.
            let contents: Vec<String> = v.entities.iter().map(|e| format!("+ /{e}")).collect();
            TimeSeriesView::new(v.title.clone())
                .with_origin("/plots")
                .with_contents(contents)
                .into()
        })
        .collect();
    let right = Vertical::new(views);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([3.0, 2.0]))
        .with_auto_layout(false)
        .with_auto_views(false)
        // The layout is the point: the tree and selection panels start folded away.
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        // Following: a file opens on its last step with every plot complete, a live viewer
        // keeps up with the run; either way one can scrub back.
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(timeline)
                .with_play_state(PlayState::Following),
        )
}
