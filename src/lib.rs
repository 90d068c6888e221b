//! PyO3 bindings of anisoterrain-core, importable as `anisoterrain._core`.
//!
//! This file only registers; each exposed area has its own file, and `errors.rs` maps the
//! core's errors to Python exceptions.
#![warn(missing_docs)]
use pyo3::prelude::*;

mod bands;
mod eroders;
mod errors;
mod estimate;
mod generate;
mod landforms;
mod random;
mod sar;

/// The module `anisoterrain._core`: every binding, registered by name.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "AnisoterrainError",
        m.py().get_type::<errors::AnisoterrainError>(),
    )?;
    m.add_function(wrap_pyfunction!(generate::mpd2d, m)?)?;
    m.add_function(wrap_pyfunction!(generate::mpd1d, m)?)?;
    m.add_function(wrap_pyfunction!(generate::cfbs_spans, m)?)?;
    m.add_function(wrap_pyfunction!(generate::cfbs_compose, m)?)?;
    m.add_function(wrap_pyfunction!(generate::all_finite, m)?)?;
    m.add_function(wrap_pyfunction!(random::philox_block, m)?)?;
    m.add_function(wrap_pyfunction!(random::philox4x32_block, m)?)?;
    m.add_function(wrap_pyfunction!(random::normals, m)?)?;
    m.add_function(wrap_pyfunction!(random::power, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::increment_sums, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::block_increment_sums, m)?)?;
    bands::register(m)?;
    landforms::register(m)?;
    eroders::register(m)?;
    m.add_function(wrap_pyfunction!(sar::sar_node_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_column_masks, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_oblique_masks, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_accumulate, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_sample_cells, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_speckle_factors, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_image_extents, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_image_masks, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_image_cells, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_image_sample, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_image_layers, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_orbit_states, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_orbit_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_splat, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_sample_radar, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_zero_doppler, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_flat_ranges, m)?)?;
    m.add_function(wrap_pyfunction!(sar::sar_invert_heights, m)?)?;
    Ok(())
}
