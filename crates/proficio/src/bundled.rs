//! The bundled example every front end offers: the LEGO cell of the paper's
//! study (`examples/lego-cell.json`: two people, a robot that fetches each kit,
//! six kits), compiled in so that the console's create form and the Python
//! `Problem.lego_cell()` need no file.

/// The bundled LEGO cell, as the text of its problem file.
pub const LEGO_CELL: &str = include_str!("../../../examples/lego-cell.json");

#[cfg(test)]
mod tests {
    #[test]
    fn the_bundled_cell_is_a_valid_problem_of_two_people_and_a_robot() {
        let cell = crate::Problem::from_json(super::LEGO_CELL).unwrap();
        assert_eq!(cell.agents().len(), 3);
        assert_eq!(cell.jobs().len(), 12);
    }
}
