use dualquat::skinning::{demo, validate, DqPalette, MatrixPalette};
use dualquat::Backend;
#[test]
fn quick() {
    let c = demo::cylinder(33, 24);
    let skin = c.skin().unwrap();
    let pose = demo::cylinder_pose(150.0, 40.0);
    for b in Backend::available() {
        let r = validate::skin_lbs(b, &skin, &MatrixPalette::from_affines(&pose)).unwrap();
        println!("lbs {r}");
        let r = validate::skin_dqs(b, &skin, &DqPalette::from_affines(&pose).unwrap()).unwrap();
        println!("dqs {r}");
    }
}
