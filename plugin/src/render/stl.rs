//! URDF `<mesh>` visuals: an STL loader ([`StlLoader`], binary and ASCII, through the `stl_io`
//! crate) that gives Bevy a `Mesh` (flat-shaded: each triangle its own normal), and the mapping of
//! URDF mesh paths to asset paths ([`UrdfPackages`]: `package://NAME/rest` to a folder of the asset
//! source). Other formats (DAE, OBJ, glTF) are not loaded: the link keeps its URDF primitives, and
//! one warning names the file.

use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext, RenderAssetUsages};
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use std::collections::HashMap;

/// Loads `.stl` files as `Mesh` assets.
#[derive(Default, TypePath)]
pub struct StlLoader;

/// Why an STL file does not load.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StlError {
    /// The file could not be read or is not STL.
    #[error("{path}: not a readable STL file: {message}")]
    Read {
        /// The asset path.
        path: String,
        /// What failed.
        message: String,
    },
}

impl AssetLoader for StlLoader {
    type Asset = Mesh;
    type Settings = ();
    type Error = StlError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        ctx: &mut LoadContext<'_>,
    ) -> Result<Mesh, StlError> {
        let path = ctx.path().to_string();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|e| StlError::Read {
                path: path.clone(),
                message: e.to_string(),
            })?;
        let stl =
            stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| StlError::Read {
                path,
                message: e.to_string(),
            })?;
        Ok(flat_mesh(&stl))
    }

    fn extensions(&self) -> &[&str] {
        &["stl", "STL"]
    }
}

/// A flat-shaded mesh of the triangles (three vertices of its own per triangle, with the
/// triangle's normal from its vertices; the file's normal is used only for a degenerate one).
pub fn flat_mesh(stl: &stl_io::IndexedMesh) -> Mesh {
    let mut positions = Vec::with_capacity(3 * stl.faces.len());
    let mut normals = Vec::with_capacity(3 * stl.faces.len());
    for f in &stl.faces {
        let v = f.vertices.map(|i| {
            let p = stl.vertices.get(i).map_or([0.0; 3], |v| v.0);
            Vec3::from_array(p)
        });
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        let n = if n.length_squared() > 0.0 {
            n.normalize()
        } else {
            Vec3::from_array(f.normal.0).normalize_or_zero()
        };
        for p in v {
            positions.push(p.to_array());
            normals.push(n.to_array());
        }
    }
    let count = positions.len() as u32;
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
    .with_inserted_indices(Indices::U32((0..count).collect()))
}

/// Where URDF mesh paths are found in the asset source: `package://NAME/rest` becomes
/// `FOLDER/rest` for a package NAME mapped to FOLDER, and `NAME/rest` otherwise (the package as a
/// folder of the asset root, as ROS lays out a workspace); a relative path stays as it is. `Default`:
/// no mapping.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct UrdfPackages(pub HashMap<String, String>);

impl UrdfPackages {
    /// The asset path of a URDF mesh `filename`, or why it has none (`file://` and absolute paths
    /// are outside the asset source).
    pub fn asset_path(&self, filename: &str) -> Result<String, String> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, rest) = rest.split_once('/').unwrap_or((rest, ""));
            return Ok(match self.0.get(name) {
                Some(folder) => format!("{}/{rest}", folder.trim_end_matches('/')),
                None => format!("{name}/{rest}"),
            });
        }
        if filename.starts_with("file://") || filename.starts_with('/') {
            return Err(format!(
                "{filename}: outside the asset source (map its package with UrdfPackages)"
            ));
        }
        Ok(filename.to_string())
    }
}

/// Whether `filename` is a format [`StlLoader`] reads.
pub fn is_stl(filename: &str) -> bool {
    filename.to_ascii_lowercase().ends_with(".stl")
}

#[cfg(test)]
mod tests {
    use super::UrdfPackages;

    #[test]
    fn package_paths_map_to_asset_folders() {
        let mut p = UrdfPackages::default();
        assert_eq!(
            p.asset_path("package://franka_description/meshes/link0.stl")
                .unwrap(),
            "franka_description/meshes/link0.stl"
        );
        p.0.insert("franka_description".into(), "robots/franka/".into());
        assert_eq!(
            p.asset_path("package://franka_description/meshes/link0.stl")
                .unwrap(),
            "robots/franka/meshes/link0.stl"
        );
        assert_eq!(p.asset_path("meshes/a.stl").unwrap(), "meshes/a.stl");
        assert!(
            p.asset_path("file:///opt/a.stl")
                .unwrap_err()
                .contains("outside")
        );
    }
}
