//! Keys to [`Action`]s. The mapping depends only on the mode (help, editor, normal); what an
//! action does in live or replay use is decided by [`crate::app::App::update`].

use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Leave the client (the daemon keeps running).
    Quit,
    /// Open or close the help.
    Help,
    /// Open or close the whole event log.
    Log,
    /// Close the help or the editor.
    Close,
    /// Live: pause or resume the run. Replay: play or pause.
    TogglePause,
    /// Live: raise the wall velocity one step. Replay: play faster.
    Increase,
    /// Live: lower the wall velocity one step. Replay: play slower.
    Decrease,
    /// Live: open the parameter editor.
    OpenEditor,
    /// Live: write a checkpoint.
    Checkpoint,
    /// Live: go back to the last good checkpoint (the way out of a guard trip).
    Rewind,
    /// Heat maps: colour only bulk cells, or every cell.
    ToggleBulk,
    /// Log overlay: scroll this many rows towards older lines (negative: newer).
    LogScroll(isize),
    /// Live, while paused: take a few steps.
    Step,
    /// Show the next field in the heat map.
    NextField,
    /// Show the previous field.
    PreviousField,
    /// Show field number `n` (0-based) of the heat map list.
    SelectField(usize),
    /// Show the next profile.
    NextProfile,
    /// Take profiles one cell higher (true) or lower.
    Height(bool),
    /// Replay: jump by this many seconds.
    SeekBy(f64),
    /// Replay: jump to the start (false) or the end (true).
    SeekEnd(bool),
    /// Replay: jump to the next (true) or previous event.
    SeekEvent(bool),
    /// Editor: select the previous (false) or next (true) parameter.
    EditorMove(bool),
    /// Editor: a typed character.
    EditorChar(char),
    /// Editor: delete the last character.
    EditorBackspace,
    /// Editor: send the value.
    EditorSubmit,
}

/// Where keys go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The views.
    Normal,
    /// The help overlay.
    Help,
    /// The event log overlay.
    Log,
    /// The parameter editor.
    Editor,
}

/// Seconds a seek key jumps in a replay.
pub(crate) const SEEK_STEP_S: f64 = 10.0;
/// Rows PgUp/PgDn scroll the log overlay.
pub(crate) const LOG_PAGE_ROWS: isize = 10;

/// The action of `key` in `mode`, if any.
pub fn action_for(key: KeyEvent, mode: Mode) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    if ctrl && matches!(key.code, KeyCode::Char('c') | KeyCode::Char('d')) {
        return Some(Action::Quit);
    }
    match mode {
        Mode::Log => match key.code {
            KeyCode::PageUp => Some(Action::LogScroll(LOG_PAGE_ROWS)),
            KeyCode::PageDown => Some(Action::LogScroll(-LOG_PAGE_ROWS)),
            KeyCode::Up | KeyCode::Char('k') => Some(Action::LogScroll(1)),
            KeyCode::Down | KeyCode::Char('j') => Some(Action::LogScroll(-1)),
            KeyCode::Home | KeyCode::Char('g') => Some(Action::LogScroll(isize::MAX / 2)),
            KeyCode::End | KeyCode::Char('G') => Some(Action::LogScroll(-(isize::MAX / 2))),
            _ => Some(Action::Close),
        },
        Mode::Help => Some(Action::Close),
        Mode::Editor => match key.code {
            KeyCode::Esc => Some(Action::Close),
            KeyCode::Enter => Some(Action::EditorSubmit),
            KeyCode::Backspace => Some(Action::EditorBackspace),
            KeyCode::Up | KeyCode::BackTab => Some(Action::EditorMove(false)),
            KeyCode::Down | KeyCode::Tab => Some(Action::EditorMove(true)),
            KeyCode::Char(c) if !ctrl => Some(Action::EditorChar(c)),
            _ => None,
        },
        Mode::Normal => match key.code {
            KeyCode::Char('q') | KeyCode::Esc => Some(Action::Quit),
            KeyCode::Char('?') | KeyCode::F(1) => Some(Action::Help),
            KeyCode::Char('L') => Some(Action::Log),
            KeyCode::Char(' ') => Some(Action::TogglePause),
            KeyCode::Char('+') | KeyCode::Char('=') | KeyCode::Char(']') | KeyCode::Char('>') => {
                Some(Action::Increase)
            }
            KeyCode::Char('-') | KeyCode::Char('_') | KeyCode::Char('[') | KeyCode::Char('<') => {
                Some(Action::Decrease)
            }
            KeyCode::Char('e') => Some(Action::OpenEditor),
            KeyCode::Char('c') => Some(Action::Checkpoint),
            KeyCode::Char('R') => Some(Action::Rewind),
            KeyCode::Char('b') => Some(Action::ToggleBulk),
            KeyCode::Char('s') => Some(Action::Step),
            KeyCode::Char('f') | KeyCode::Tab => Some(Action::NextField),
            KeyCode::Char('F') | KeyCode::BackTab => Some(Action::PreviousField),
            KeyCode::Char(d @ '0'..='9') => {
                let n = d.to_digit(10).unwrap_or(0) as usize;
                Some(Action::SelectField(if n == 0 { 9 } else { n - 1 }))
            }
            KeyCode::Char('v') => Some(Action::NextProfile),
            KeyCode::Up | KeyCode::Char('k') => Some(Action::Height(true)),
            KeyCode::Down | KeyCode::Char('j') => Some(Action::Height(false)),
            KeyCode::Left | KeyCode::Char('h') => Some(Action::SeekBy(-SEEK_STEP_S)),
            KeyCode::Right | KeyCode::Char('l') => Some(Action::SeekBy(SEEK_STEP_S)),
            KeyCode::Home | KeyCode::Char('g') => Some(Action::SeekEnd(false)),
            KeyCode::End | KeyCode::Char('G') => Some(Action::SeekEnd(true)),
            KeyCode::Char('n') => Some(Action::SeekEvent(true)),
            KeyCode::Char('p') | KeyCode::Char('N') => Some(Action::SeekEvent(false)),
            _ => None,
        },
    }
}

/// Every key of the normal mode, for the help: (keys, what they do live, in a replay).
pub const KEYS: &[(&str, &str, &str)] = &[
    ("space", "pause / resume the run", "play / pause"),
    (
        "+ / -",
        "wall velocity up / down one step",
        "faster / slower ×0.25…×16",
    ),
    ("e", "edit wall velocity, end time, rates…", "—"),
    ("c", "write a checkpoint", "—"),
    ("R", "rewind to the last good checkpoint", "—"),
    ("s", "take 100 steps (while paused)", "—"),
    ("← / →", "—", "back / forward 10 s"),
    ("Home / End", "—", "start / end"),
    ("n / p", "—", "next / previous event"),
    ("f / F, Tab", "next / previous heat-map field", "same"),
    ("1 … 0", "field φ θx σxx σyy σzz τ P μ γ̇ v_x", "same"),
    ("v", "next profile: θx(y) φ(y) v_x(y) h(y)", "same"),
    ("↑ / ↓", "profile height up / down one cell", "same"),
    ("b", "heat map: bulk cells only / all cells", "same"),
    ("L", "the whole event log (PgUp/PgDn scroll)", "same"),
    ("?", "this help", "same"),
    ("q, Esc", "detach (the daemon keeps running)", "quit"),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    #[test]
    fn keys_map_by_mode() {
        assert_eq!(
            action_for(key(KeyCode::Char(' ')), Mode::Normal),
            Some(Action::TogglePause)
        );
        assert_eq!(
            action_for(key(KeyCode::Char('q')), Mode::Normal),
            Some(Action::Quit)
        );
        assert_eq!(
            action_for(key(KeyCode::Char('q')), Mode::Help),
            Some(Action::Close)
        );
        assert_eq!(
            action_for(key(KeyCode::Char('q')), Mode::Editor),
            Some(Action::EditorChar('q'))
        );
        assert_eq!(
            action_for(key(KeyCode::Char('0')), Mode::Normal),
            Some(Action::SelectField(9))
        );
        assert_eq!(
            action_for(
                KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL),
                Mode::Editor
            ),
            Some(Action::Quit)
        );
    }
}
