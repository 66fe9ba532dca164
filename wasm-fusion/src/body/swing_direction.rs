//! Which way round the swing axis points (toes up positive), from several cues rather than one:
//! a recording whose forward and backward rotation lobes are nearly equal gives the lobe rule
//! ([`super::sagittal_axis`]) no clear answer, and a reversed axis puts heel strike at toe off.
//! Each cue votes between −1 (the other way) and +1 (this way) for a candidate direction:
//!
//! * **lobes**: the swing is the largest single turn of a foot's cycle (a shank's fastest);
//! * **flat phases**: a foot's swing lobe is bordered by the push-off and the loading response,
//!   never by a still foot; the lobes of the reversed direction (push-off, loading) each touch
//!   the foot-flat phase;
//! * **stance share**: with the right direction stances (heel strike → toe off) last 50–80 % of a
//!   stride; reversed, heel strike falls near toe off and stances come out at 25–45 %;
//! * **heel first**: the foot lands toes up and leaves toes down (a shank: tilted forward, then
//!   back);
//! * **forward travel**: the foot's displacement from one mid-stance to the next, integrated
//!   with zero-velocity updates, points along its forward axis (`up × swing axis`): forwards for
//!   the right direction (walking backwards would reverse it).
//!
//! The direction with the larger sum of votes is taken; the confidence is (votes for − votes
//! against) / (all votes); a cue voting clearly against (≤ −`CLEAR_VOTE`), or a confidence
//! below `MIN_CONFIDENCE`, makes the recording **ambiguous**, reported with the cues that
//! disagree, never silently.

use crate::json::Json;

/// A vote this strong against the chosen direction makes it ambiguous.
const CLEAR_VOTE: f64 = 0.25;
/// Confidence below which the direction is ambiguous.
const MIN_CONFIDENCE: f64 = 0.5;

/// One cue's vote for the chosen direction (−1 … +1; 0 when it has nothing to say).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionCue {
    pub name: &'static str,
    pub vote: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SwingDirection {
    pub cues: Vec<DirectionCue>,
    pub confidence: f64,
    pub ambiguous: bool,
    pub reason: Option<String>,
}

/// Weigh votes cast for the "+" candidate: whether "+" is taken, and the verdict (votes then
/// given for the direction taken).
pub fn weigh(votes_for_plus: &[(&'static str, f64)]) -> (bool, SwingDirection) {
    let total: f64 = votes_for_plus.iter().map(|v| v.1).sum();
    let plus = total >= 0.0;
    let sign = if plus { 1.0 } else { -1.0 };
    let cues: Vec<DirectionCue> =
        votes_for_plus.iter().map(|&(name, v)| DirectionCue { name, vote: (sign * v).clamp(-1.0, 1.0) }).collect();
    let (pro, contra): (f64, f64) =
        cues.iter().fold((0.0, 0.0), |(p, c), q| (p + q.vote.max(0.0), c + (-q.vote).max(0.0)));
    let confidence = if pro + contra > 0.0 { (pro - contra) / (pro + contra) } else { 0.0 };
    let against: Vec<&DirectionCue> = cues.iter().filter(|c| c.vote <= -CLEAR_VOTE).collect();
    let ambiguous = !against.is_empty() || confidence < MIN_CONFIDENCE;
    let reason = ambiguous.then(|| {
        let list = |v: Vec<&DirectionCue>| {
            v.iter().map(|c| format!("{} ({:+.2})", c.name, c.vote)).collect::<Vec<_>>().join(", ")
        };
        let for_it = list(cues.iter().filter(|c| c.vote > 0.0).collect());
        let contra_list = list(cues.iter().filter(|c| c.vote < 0.0).collect());
        format!(
            "the swing direction is ambiguous (confidence {confidence:.2}): for it {}; against it {}",
            if for_it.is_empty() { "none".into() } else { for_it },
            if contra_list.is_empty() { "none".into() } else { contra_list }
        )
    });
    (plus, SwingDirection { cues, confidence, ambiguous, reason })
}

impl SwingDirection {
    pub fn to_json(&self) -> Json {
        Json::Obj(vec![
            ("confidence".into(), Json::Num(self.confidence)),
            ("ambiguous".into(), Json::Bool(self.ambiguous)),
            ("reason".into(), self.reason.clone().map_or(Json::Null, Json::Str)),
            ("cues".into(), Json::Obj(self.cues.iter().map(|c| (c.name.to_string(), Json::Num(c.vote))).collect())),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agreeing_cues_are_confident_and_a_clear_dissent_is_ambiguous() {
        let (plus, d) = weigh(&[("lobes", 0.6), ("stance share", 1.0), ("forward travel", 1.0)]);
        assert!(plus && !d.ambiguous && d.confidence == 1.0 && d.reason.is_none(), "{d:?}");
        let (plus, d) = weigh(&[("lobes", 0.05), ("stance share", -1.0), ("forward travel", -1.0)]);
        assert!(!plus && !d.ambiguous, "small contrary lobes are outvoted: {d:?}");
        assert_eq!(d.cues[0].vote, -0.05);
        let (plus, d) = weigh(&[("lobes", 0.9), ("stance share", -0.8), ("forward travel", 0.2)]);
        assert!(plus && d.ambiguous, "{d:?}");
        let reason = d.reason.unwrap();
        assert!(reason.contains("against it stance share (-0.80)"), "{reason}");
    }
}
