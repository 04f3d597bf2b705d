//! Reading configuration files: the checks every TOML file of the workspace
//! gets before it is parsed.

use std::path::Path;

use crate::EnvError;

/// Why `text` cannot be a whole configuration file, if it cannot: it is
/// empty (nothing but blank lines and comments), which would silently mean
/// "every default", or its last line has no line break, as a file cut short
/// mid-line (a partial copy, a full disk) would not (`episodes = 1000` cut
/// to `episodes = 10` still parses). A file cut at a line break cannot be
/// told from a shorter file; the run folder's `config.toml` records what ran.
pub fn config_text_problem(text: &str) -> Option<&'static str> {
    let stated = text.lines().any(|line| {
        let line = line.trim();
        !line.is_empty() && !line.starts_with('#')
    });
    if !stated {
        Some(
            "the file is empty (nothing but blank lines and comments); a configuration file \
             states at least one key, and leaving the option out gives the defaults",
        )
    } else if !text.ends_with('\n') {
        Some(
            "the last line has no line break, as a file cut short mid-line would not: check \
             that the file is complete, and end it with a newline",
        )
    } else {
        None
    }
}

/// Reads the configuration file `path`, refused as [`config_text_problem`] says.
pub fn read_config_file(path: &Path) -> Result<String, EnvError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| EnvError::Invalid(format!("reading {}: {e}", path.display())))?;
    match config_text_problem(&text) {
        Some(why) => Err(EnvError::Invalid(format!("{}: {why}", path.display()))),
        None => Ok(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_and_cut_files_are_refused() {
        assert!(config_text_problem("").unwrap().contains("empty"));
        assert!(
            config_text_problem("\n# only a comment\n  \n")
                .unwrap()
                .contains("empty")
        );
        assert!(
            config_text_problem("episodes = 10")
                .unwrap()
                .contains("line break")
        );
        assert_eq!(config_text_problem("episodes = 1000\n"), None);
        assert_eq!(config_text_problem("# a note\nwidth = 5\r\n"), None);
    }
}
