//! What the variable table generates for the Quadrotor.

use plant::Quadrotor;

#[test]
fn every_real_variable_has_a_unit() {
    let xml = fmu::model_description_xml::<Quadrotor>().unwrap();
    for block in xml.split("<ScalarVariable").skip(1) {
        if block.contains("<Real") {
            assert!(block.contains("unit=\""), "a Real without a unit: {block}");
        }
    }
}
