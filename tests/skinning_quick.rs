use dualquat::skinning::gltf::Model;
#[test]
fn quick() {
    for f in ["tests/data/simple_skin_assimp.gltf", "tests/data/Fox.glb"] {
        let m = Model::load(f).unwrap();
        println!("{f}: {} verts, {} joints, {} tris, normals {}, anims {:?}", m.skin().len(), m.joint_count(), m.triangles().len(), m.skin().normals().is_some(),
          m.animations().iter().map(|a| (a.name.clone(), a.time_range())).collect::<Vec<_>>());
        let pal = m.joint_matrices(None, 0.0);
        println!("{:?}", &pal[..2]);
    }
}
