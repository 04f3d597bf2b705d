//! Rule presets as plain data, and the validated [`Scenario`] every simulation runs on.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::EnvError;

/// How a free fly moves at the end of a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlyMoves {
    /// Uniformly to one of its in-bounds 4-neighbours: a fly never stays (`paper`).
    Neighbours,
    /// One of the four directions or stay, each with probability 1/5; a pick
    /// that leaves the grid stays (ma-gym).
    UniformFive,
}

/// The named rule presets of SPEC section 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The source paper's rules, read literally (the default).
    #[default]
    Paper,
    /// `paper`, except that a fly landing on a spider is captured too.
    Contact,
    /// Compatibility with ma-gym's `PredatorPrey10x10-v4` as used by the public
    /// multiagent-rollout code.
    MaGym,
}

impl Preset {
    /// Every preset, in documentation order.
    pub const ALL: [Preset; 3] = [Preset::Paper, Preset::Contact, Preset::MaGym];

    /// The preset's name as written in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Contact => "contact",
            Preset::MaGym => "ma-gym",
        }
    }

    /// The preset's full rule set.
    pub fn rules(self) -> Rules {
        let paper = Rules {
            width: 10,
            height: 10,
            max_steps: 500,
            stay: false,
            spider_collisions: true,
            capture_on_spider_move: true,
            capture_on_fly_landing: false,
            fly_moves: FlyMoves::Neighbours,
            reset_margin: 0,
        };
        match self {
            Preset::Paper => paper,
            Preset::Contact => Rules {
                capture_on_fly_landing: true,
                ..paper
            },
            Preset::MaGym => Rules {
                max_steps: 200,
                stay: true,
                spider_collisions: false,
                capture_on_spider_move: false,
                capture_on_fly_landing: true,
                fly_moves: FlyMoves::UniformFive,
                reset_margin: 1,
                ..paper
            },
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = EnvError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| EnvError::UnknownPreset(s.to_owned()))
    }
}

/// One complete rule set. Every field can be set on its own; the presets are
/// just named values of this type ([`Preset::rules`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rules {
    /// Grid width (cells along `x`).
    pub width: u16,
    /// Grid height (cells along `y`).
    pub height: u16,
    /// The episode is truncated when `t` reaches this.
    pub max_steps: u32,
    /// Whether spiders have the fifth action, `Stay`.
    pub stay: bool,
    /// Whether a spider is blocked by a cell another spider holds. Spiders act
    /// one at a time in identity order, so a spider sees where lower
    /// identities already moved (`paper`). Without collisions the order has no
    /// effect and the moves are simultaneous (ma-gym).
    pub spider_collisions: bool,
    /// Whether a spider that moves onto active flies captures them.
    pub capture_on_spider_move: bool,
    /// Whether a fly that ends its move on a spider's cell is captured.
    pub capture_on_fly_landing: bool,
    /// How free flies move.
    pub fly_moves: FlyMoves,
    /// Reset places pieces only on cells with `x < width − margin` and
    /// `y < height − margin` (ma-gym's off-by-one uses 1).
    pub reset_margin: u16,
}

impl Default for Rules {
    fn default() -> Self {
        Preset::Paper.rules()
    }
}

/// A rules file: an optional preset to start from, then any fields to override.
///
/// `preset = "contact"` alone gives the `contact` rules; a file that sets every
/// field needs no preset. Unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // Each field overrides the `Rules` field of the same name.
pub struct RulesFile {
    /// The preset to start from (`paper` when absent).
    pub preset: Option<Preset>,
    pub width: Option<u16>,
    pub height: Option<u16>,
    pub max_steps: Option<u32>,
    pub stay: Option<bool>,
    pub spider_collisions: Option<bool>,
    pub capture_on_spider_move: Option<bool>,
    pub capture_on_fly_landing: Option<bool>,
    pub fly_moves: Option<FlyMoves>,
    pub reset_margin: Option<u16>,
}

impl From<Rules> for RulesFile {
    /// Every field set, no preset: the file that writes `rules` out in full.
    fn from(rules: Rules) -> RulesFile {
        RulesFile {
            preset: None,
            width: Some(rules.width),
            height: Some(rules.height),
            max_steps: Some(rules.max_steps),
            stay: Some(rules.stay),
            spider_collisions: Some(rules.spider_collisions),
            capture_on_spider_move: Some(rules.capture_on_spider_move),
            capture_on_fly_landing: Some(rules.capture_on_fly_landing),
            fly_moves: Some(rules.fly_moves),
            reset_margin: Some(rules.reset_margin),
        }
    }
}

impl RulesFile {
    /// The preset with every given field overridden (not yet validated).
    pub fn resolve(&self) -> Rules {
        let base = self.preset.unwrap_or_default().rules();
        Rules {
            width: self.width.unwrap_or(base.width),
            height: self.height.unwrap_or(base.height),
            max_steps: self.max_steps.unwrap_or(base.max_steps),
            stay: self.stay.unwrap_or(base.stay),
            spider_collisions: self.spider_collisions.unwrap_or(base.spider_collisions),
            capture_on_spider_move: self
                .capture_on_spider_move
                .unwrap_or(base.capture_on_spider_move),
            capture_on_fly_landing: self
                .capture_on_fly_landing
                .unwrap_or(base.capture_on_fly_landing),
            fly_moves: self.fly_moves.unwrap_or(base.fly_moves),
            reset_margin: self.reset_margin.unwrap_or(base.reset_margin),
        }
    }
}

/// The largest grid side accepted, so that cell indices fit comfortably in `u32`.
pub const MAX_SIDE: u16 = 1024;

impl Rules {
    /// Parses a rules file (see [`RulesFile`]) and validates the result.
    pub fn from_toml(text: &str) -> Result<Rules, EnvError> {
        let file: RulesFile = toml::from_str(text).map_err(|e| EnvError::Toml(e.to_string()))?;
        let rules = file.resolve();
        rules.validate()?;
        Ok(rules)
    }

    /// Rules from a preset name (`paper`, `contact`, `ma-gym`) or the path of
    /// a rules file (see [`RulesFile`]): what every `--rules` option and the
    /// Python binding's `rules=` accept. The errors name the file.
    pub fn from_spec(spec: &str) -> Result<Rules, EnvError> {
        if let Ok(preset) = spec.parse::<Preset>() {
            return Ok(preset.rules());
        }
        let path = std::path::Path::new(spec);
        if !path.exists() {
            return Err(EnvError::Invalid(format!(
                "rules {spec:?} is neither a preset (paper, contact, ma-gym) nor an existing \
                 TOML file"
            )));
        }
        let text = crate::read_config_file(path)?;
        Rules::from_toml(&text).map_err(|e| match e {
            EnvError::Toml(message) => EnvError::Toml(format!("{spec}: {message}")),
            other => EnvError::Invalid(format!("in rules file {spec}: {other}")),
        })
    }

    /// The rules as a complete TOML document (every field, no preset).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("rules always serialise")
    }

    /// Checks the rules on their own (grid size, step limit, compatible options).
    pub fn validate(&self) -> Result<(), EnvError> {
        if self.width == 0 || self.height == 0 {
            return Err(EnvError::EmptyGrid {
                width: self.width,
                height: self.height,
            });
        }
        if self.width > MAX_SIDE || self.height > MAX_SIDE {
            return Err(EnvError::Invalid(format!(
                "grid {}×{} is larger than the supported {MAX_SIDE}×{MAX_SIDE}",
                self.width, self.height
            )));
        }
        if self.max_steps == 0 {
            return Err(EnvError::Invalid("max_steps must be at least 1".into()));
        }
        if self.reset_margin >= self.width || self.reset_margin >= self.height {
            return Err(EnvError::Invalid(format!(
                "reset_margin {} leaves no cell to start on in a {}×{} grid",
                self.reset_margin, self.width, self.height
            )));
        }
        if !self.capture_on_spider_move && !self.capture_on_fly_landing {
            return Err(EnvError::Invalid(
                "capture_on_spider_move and capture_on_fly_landing are both false: \
                 no fly could ever be captured"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Number of spider actions: 4, or 5 with `stay`.
    pub fn action_count(&self) -> usize {
        if self.stay { 5 } else { 4 }
    }

    /// Number of cells a reset may place a piece on.
    pub fn start_cells(&self) -> usize {
        usize::from(self.width - self.reset_margin) * usize::from(self.height - self.reset_margin)
    }

    /// Number of cells in the grid.
    pub fn cells(&self) -> usize {
        usize::from(self.width) * usize::from(self.height)
    }
}

/// Validated rules plus the number of spiders and flies: the only thing the
/// simulation accepts, so every step can rely on a consistent shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Scenario {
    rules: Rules,
    spiders: usize,
    flies: usize,
}

impl Scenario {
    /// Validates `rules` and the piece counts together.
    pub fn new(rules: Rules, spiders: usize, flies: usize) -> Result<Scenario, EnvError> {
        rules.validate()?;
        if spiders == 0 {
            return Err(EnvError::Invalid(
                "a scenario needs at least one spider".into(),
            ));
        }
        if flies == 0 {
            return Err(EnvError::Invalid(
                "a scenario needs at least one fly".into(),
            ));
        }
        if spiders > usize::from(u16::MAX) || flies > usize::from(u16::MAX) {
            return Err(EnvError::Invalid(format!(
                "{spiders} spiders × {flies} flies is more than this crate supports (65535 each)"
            )));
        }
        if spiders + flies > rules.start_cells() {
            return Err(EnvError::TooManyPieces {
                pieces: spiders + flies,
                cells: rules.start_cells(),
            });
        }
        Ok(Scenario {
            rules,
            spiders,
            flies,
        })
    }

    /// The `paper` rules with the given piece counts.
    pub fn paper(spiders: usize, flies: usize) -> Result<Scenario, EnvError> {
        Scenario::new(Preset::Paper.rules(), spiders, flies)
    }

    /// The rules.
    pub fn rules(&self) -> &Rules {
        &self.rules
    }

    /// Number of spiders `N`.
    pub fn spiders(&self) -> usize {
        self.spiders
    }

    /// Number of flies `M`.
    pub fn flies(&self) -> usize {
        self.flies
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_files_round_trip() {
        for preset in Preset::ALL {
            let rules = preset.rules();
            assert_eq!(Rules::from_toml(&rules.to_toml()).unwrap(), rules);
            let named = format!("preset = \"{preset}\"");
            assert_eq!(Rules::from_toml(&named).unwrap(), rules);
        }
    }

    #[test]
    fn a_field_overrides_its_preset() {
        let rules = Rules::from_toml("preset = \"ma-gym\"\nmax_steps = 7").unwrap();
        assert_eq!(rules.max_steps, 7);
        assert!(rules.stay);
    }

    #[test]
    fn bad_rules_say_what_is_wrong() {
        let check = |text: &str, needle: &str| {
            let err = Rules::from_toml(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{err:?} should mention {needle:?}");
        };
        check("colour = 3", "colour");
        check("preset = \"chess\"", "chess");
        check("width = 0", "empty");
        check("max_steps = 0", "max_steps");
        check("reset_margin = 10", "reset_margin");
        check(
            "capture_on_spider_move = false",
            "no fly could ever be captured",
        );
    }

    #[test]
    fn scenario_rejects_impossible_piece_counts() {
        let err = Scenario::new(Preset::Paper.rules(), 60, 41).unwrap_err();
        assert!(matches!(
            err,
            EnvError::TooManyPieces {
                pieces: 101,
                cells: 100
            }
        ));
        assert!(Scenario::paper(0, 1).is_err());
        assert!(Scenario::paper(1, 0).is_err());
        // ma-gym starts pieces on 9 × 9 cells only.
        assert!(Scenario::new(Preset::MaGym.rules(), 41, 41).is_err());
        assert!(Scenario::new(Preset::MaGym.rules(), 41, 40).is_ok());
    }

    #[test]
    fn rules_by_name_or_file() {
        assert_eq!(Rules::from_spec("ma-gym").unwrap(), Preset::MaGym.rules());
        let err = Rules::from_spec("no-such-preset").unwrap_err().to_string();
        assert!(err.contains("neither a preset"), "{err}");
        let dir = std::env::temp_dir().join(format!("pursuit-rules-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("rules.toml");
        std::fs::write(&file, "preset = \"contact\"\nwidth = 6").unwrap();
        let spec = file.to_str().unwrap();
        // A last line without its line break is what a cut file looks like.
        let err = Rules::from_spec(spec).unwrap_err().to_string();
        assert!(
            err.contains("line break") && err.contains("rules.toml"),
            "{err}"
        );
        std::fs::write(&file, "preset = \"contact\"\nwidth = 6\n").unwrap();
        let rules = Rules::from_spec(spec).unwrap();
        assert_eq!((rules.width, rules.capture_on_fly_landing), (6, true));
        std::fs::write(&file, "colour = 3\n").unwrap();
        let err = Rules::from_spec(spec).unwrap_err().to_string();
        assert!(
            err.contains("colour") && err.contains("rules.toml"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn preset_names_parse() {
        for preset in Preset::ALL {
            assert_eq!(preset.name().parse::<Preset>().unwrap(), preset);
        }
        assert!("Paper".parse::<Preset>().is_err());
    }
}
