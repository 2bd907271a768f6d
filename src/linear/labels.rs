//! Physical names of the blade-mode states in pole labels: a pole's participation label
//! says `rotor.mode{j}` (the j-th blade mode by frequency); these helpers name the mode
//! by kind and order instead (`rotor.torsion1.regressing`), so a label keeps its meaning
//! when blade modes cross along a sweep. Used by the sweep's `poles` table and by its
//! pole references alike.
use crate::blade::BladeModes;

/// Blade-mode names by kind and order (`flap1`, `lag1`, `torsion1`, …), in mode order.
pub fn blade_mode_names(modes: &BladeModes) -> Vec<String> {
    let mut count = std::collections::HashMap::new();
    modes
        .modes
        .iter()
        .map(|m| {
            let c = count.entry(m.kind.as_str()).or_insert(0);
            *c += 1;
            format!("{}{}", m.kind.as_str(), c)
        })
        .collect()
}

/// Replaces `rotor.mode{j}` in a pole label by the blade mode's name (`names` from
/// [`blade_mode_names`]); other labels are returned unchanged.
pub fn physical_label(label: &str, names: &[String]) -> String {
    if let Some(rest) = label.strip_prefix("rotor.mode") {
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if let Some(name) = digits
            .parse::<usize>()
            .ok()
            .and_then(|j| names.get(j.wrapping_sub(1)))
        {
            return format!("rotor.{name}{}", &rest[digits.len()..]);
        }
    }
    label.to_string()
}
