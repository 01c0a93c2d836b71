//! Reading `--params FILE`: the file's bytes, parsed by the library
//! ([`pumpgrind::pneumatic::params_text::parse`]: any subset of the parameters, as bare numbers
//! or as the entry objects that `pumpgrind params --json` prints, on top of the built-in
//! defaults). Every error is one line that starts with the file name.

use std::path::Path;

use pumpgrind::pneumatic::params_text;
use pumpgrind::{ParamSet, Params};

use super::InputError;

/// Defaults with the overrides of `path` (if any) applied, and the validated SI set.
pub fn load(path: Option<&Path>) -> anyhow::Result<(ParamSet, Params)> {
    let Some(path) = path else {
        let set = ParamSet::defaults();
        let params = set.resolve()?;
        return Ok((set, params));
    };
    let name = path.display().to_string();
    let bytes = super::input::read(path).map_err(|e| InputError(format!("{name}: {e}")))?;
    params_text::parse(&bytes, &name).map_err(|e| InputError(e.to_string()).into())
}

/// The parameter set of a params file's contents; `name` is used for the override origin.
/// The error is the message after the file name (it starts with `:` or `: `). For the input
/// layer's property tests (`input_props`).
#[cfg(test)]
pub fn load_bytes(name: &str, bytes: &[u8]) -> Result<(ParamSet, Params), String> {
    params_text::parse(bytes, name).map_err(|e| e.detail)
}
