//! The self-contained HTML player: the template `assets/player.html` with
//! the record injected as JSON.

use crate::{Replay, ReplayError};

/// The player page. It holds two placeholders: `__REPLAY_TITLE__` (in
/// `<title>` and the heading, HTML-escaped text) and `__REPLAY_DATA__` (the
/// content of `<script type="application/json" id="replay-data">`).
pub const PLAYER_TEMPLATE: &str = include_str!("../assets/player.html");

const TITLE: &str = "__REPLAY_TITLE__";
const DATA: &str = "__REPLAY_DATA__";

/// The record as JSON that is safe inside a `<script>` element: `<`, `>` and
/// `&` can appear only inside JSON strings (method and rules names), where
/// their `\u` escapes mean the same, so no `</script>` or `<!--` can end or
/// change the element early.
fn script_json(replay: &Replay) -> Result<String, ReplayError> {
    Ok(serde_json::to_string(replay)?
        .replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026"))
}

fn escape_text(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The title of a replay: its methods, cell, seed and episode.
pub(crate) fn title(replay: &Replay) -> String {
    let methods: Vec<&str> = replay.tracks.iter().map(|t| t.method.as_str()).collect();
    format!(
        "{} · {} × {} · {} rules · seed {} · episode {}",
        methods.join(" vs "),
        replay.spiders,
        replay.flies,
        replay.rules,
        replay.seed,
        replay.episode
    )
}

/// The player page for `replay`: one file, no network.
pub fn html(replay: &Replay) -> Result<String, ReplayError> {
    Ok(PLAYER_TEMPLATE
        .replace(TITLE, &escape_text(&title(replay)))
        .replace(DATA, &script_json(replay)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EpisodeSpec, record};
    use pursuit_env::Scenario;
    use pursuit_heuristics::Heuristic;
    use pursuit_reward::RewardConfig;

    fn replay() -> Replay {
        let spec = EpisodeSpec {
            rules: "paper".into(),
            reward: RewardConfig::default(),
            seed: 3,
            episode: 0,
            episodes: 1,
        };
        record(
            &Scenario::paper(2, 3).unwrap(),
            &[&Heuristic::Closest],
            &spec,
        )
        .unwrap()
    }

    fn embedded(page: &str) -> &str {
        let open = "<script type=\"application/json\" id=\"replay-data\">";
        let start = page.find(open).unwrap() + open.len();
        let end = start + page[start..].find("</script>").unwrap();
        &page[start..end]
    }

    #[test]
    fn the_template_has_each_placeholder() {
        assert_eq!(PLAYER_TEMPLATE.matches(DATA).count(), 1);
        assert!(PLAYER_TEMPLATE.contains(TITLE));
        // Nothing in the page may fetch anything.
        for remote in [
            "src=",
            "href=",
            "url(",
            "@import",
            "fetch(",
            "XMLHttpRequest",
        ] {
            assert!(!PLAYER_TEMPLATE.contains(remote), "{remote}");
        }
    }

    #[test]
    fn the_page_embeds_the_record() {
        let replay = replay();
        let page = html(&replay).unwrap();
        assert!(!page.contains(DATA) && !page.contains(TITLE));
        // The page holds exactly the record's JSON (the browser parses it
        // exactly; serde_json's default float parser may be an ulp off).
        assert_eq!(embedded(&page), serde_json::to_string(&replay).unwrap());
        let back: Replay = serde_json::from_str(embedded(&page)).unwrap();
        assert_eq!(back.tracks[0].steps, replay.tracks[0].steps);
    }

    #[test]
    fn a_hostile_name_cannot_close_the_script() {
        let mut replay = replay();
        replay.tracks[0].method = "</script><script>alert(1)</script><!--&".into();
        let page = html(&replay).unwrap();
        let json = embedded(&page);
        assert!(!json.contains('<'));
        let back: Replay = serde_json::from_str(json).unwrap();
        assert_eq!(back.tracks[0].method, replay.tracks[0].method);
        assert!(page.contains("&lt;/script&gt;"));
    }
}
