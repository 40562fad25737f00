//! Every heat-map field the client offers is a per-cell entry of the published catalogue, so a
//! renamed field cannot silently leave a blank view.

use lsc_shared::fields::{CATALOGUE, Shape};
use lsc_tui::app::HEATMAP_FIELDS;

#[test]
fn every_heat_map_field_is_a_cell_field_of_the_catalogue() {
    for name in HEATMAP_FIELDS {
        let entry = CATALOGUE
            .iter()
            .find(|e| e.name == name)
            .unwrap_or_else(|| panic!("heat-map field {name} is not in the catalogue"));
        assert_eq!(entry.shape, Shape::Cells, "{name} is not a per-cell field");
    }
}
