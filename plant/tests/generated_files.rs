//! The committed variable reference must be what the variable table generates now.

use quadrotor_plant::Quadrotor;

#[test]
fn docs_variable_table_is_up_to_date() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../docs/variables/Quadrotor.md"
    );
    let committed = std::fs::read_to_string(path).expect("docs/variables/Quadrotor.md exists");
    assert!(
        committed == fmu::variable_docs::<Quadrotor>(),
        "docs/variables/Quadrotor.md is stale: run `make docs` and commit the result"
    );
}

#[test]
fn every_output_and_parameter_has_a_unit_or_is_not_real() {
    let xml = fmu::model_description_xml::<Quadrotor>();
    for block in xml.split("<ScalarVariable").skip(1) {
        if block.contains("<Real") {
            assert!(block.contains("unit=\""), "a Real without a unit: {block}");
        }
    }
}
