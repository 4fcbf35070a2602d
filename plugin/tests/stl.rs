//! URDF `<mesh>` visuals: an STL file (a tetrahedron, binary) loads through the asset server as a
//! flat-shaded `Mesh`, one vertex per triangle corner with the triangle's outward normal; a file
//! that is not STL is a load failure with the path, not a panic.
#![cfg(feature = "render")]

use bevy::asset::LoadState;
use bevy::prelude::*;
use bevy_impact_map::render::StlLoader;
use stl_io::{Normal, Triangle, Vertex};

fn app(root: &std::path::Path) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(AssetPlugin {
            file_path: root.to_string_lossy().into_owned(),
            ..Default::default()
        })
        .init_asset::<Mesh>()
        .init_asset_loader::<StlLoader>();
    app
}

#[test]
fn an_stl_tetrahedron_loads_as_a_flat_mesh_and_garbage_fails() {
    let dir = std::env::temp_dir().join(format!("impact-map-stl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let v = [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ];
    let tri = |a: usize, b: usize, c: usize| Triangle {
        normal: Normal::new([0.0, 0.0, 0.0]),
        vertices: [Vertex::new(v[a]), Vertex::new(v[b]), Vertex::new(v[c])],
    };
    // outward winding
    let faces = [tri(0, 2, 1), tri(0, 1, 3), tri(0, 3, 2), tri(1, 2, 3)];
    let mut f = std::fs::File::create(dir.join("tet.stl")).unwrap();
    stl_io::write_stl(&mut f, faces.iter()).unwrap();
    std::fs::write(dir.join("bad.stl"), b"not an stl file").unwrap();
    let mut app = app(&dir);
    let server = app.world().resource::<AssetServer>().clone();
    let good: Handle<Mesh> = server.load("tet.stl");
    let bad: Handle<Mesh> = server.load("bad.stl");
    for _ in 0..500 {
        app.update();
        let done = |h: &Handle<Mesh>| {
            matches!(
                server.get_load_state(h),
                Some(LoadState::Loaded) | Some(LoadState::Failed(_))
            )
        };
        if done(&good) && done(&bad) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let meshes = app.world().resource::<Assets<Mesh>>();
    let mesh = meshes.get(&good).expect("the tetrahedron loads");
    assert_eq!(mesh.count_vertices(), 12);
    let Some(bevy::mesh::VertexAttributeValues::Float32x3(normals)) =
        mesh.attribute(Mesh::ATTRIBUTE_NORMAL)
    else {
        panic!("normals");
    };
    let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        panic!("positions");
    };
    // each normal points away from the tetrahedron's centroid
    let centroid = Vec3::splat(0.025);
    for (p, n) in positions.iter().zip(normals) {
        let (p, n) = (Vec3::from_array(*p), Vec3::from_array(*n));
        assert!((n.length() - 1.0).abs() < 1e-6);
        assert!((p - centroid).dot(n) > 0.0, "inward normal at {p}");
    }
    match server.get_load_state(&bad) {
        Some(LoadState::Failed(e)) => assert!(e.to_string().contains("bad.stl"), "{e}"),
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}
