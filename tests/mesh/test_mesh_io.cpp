// Loading meshes with assimp: formats, polygons, merged vertices, and the
// messages for files that cannot be used.
#include "mesh_test_util.h"

#include "pbls/base/error.h"
#include "pbls/mesh/generate.h"
#include "pbls/mesh/repair.h"

#include <doctest/doctest.h>

using namespace pbls;
using mesh_test::write_text;

namespace {

// The message of the pbls::Error that f throws ("" if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("load: OBJ quads with per-corner normals become a closed triangle mesh") {
  // Each quad corner carries its own normal and texture coordinate, so assimp
  // sees 24 distinct corners; only positions may decide the merge.
  const std::string path = write_text("cube_quads.obj", R"(v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 0 1 0
vn -1 0 0
vn 1 0 0
f 1/1/1 4/2/1 3/3/1 2/4/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 4/1/4 8/2/4 7/3/4 3/4/4
f 1/1/5 5/2/5 8/3/5 4/4/5
f 2/1/6 3/2/6 7/3/6 6/4/6
)");
  MeshReport rep;
  const TriangleMesh m = load_mesh(path, &rep);
  CHECK(m.num_vertices() == 8);
  CHECK(m.num_faces() == 12);
  CHECK(rep.polygons_split == 6);
  CHECK(rep.boundary_edges == 0);
  CHECK(rep.non_manifold_edges == 0);
  CHECK(rep.closed());
  CHECK(rep.faces_reoriented == 0);
  CHECK(rep.patches_inverted == 0);
}

TEST_CASE("load: an STL triangle soup is welded into a closed tetrahedron") {
  const std::string path = write_text("tetra.stl", R"(solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 1 0
vertex 1 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 0 1
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 1
vertex 0 1 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 1 0 0
vertex 0 1 0
vertex 0 0 1
endloop
endfacet
endsolid t
)");
  MeshReport rep;
  const TriangleMesh m = load_mesh(path, &rep);
  CHECK(m.num_vertices() == 4);
  CHECK(m.num_faces() == 4);
  CHECK(rep.vertices_merged == 8);
  CHECK(rep.closed());
}

TEST_CASE("load: parts that assimp keeps apart (one per material) are welded") {
  const std::string path = write_text("two_materials.obj", R"(v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
usemtl red
f 1 3 2
f 1 2 4
usemtl blue
f 1 4 3
f 2 3 4
)");
  MeshReport rep;
  const TriangleMesh m = load_mesh(path, &rep);
  CHECK(m.num_vertices() == 4);
  CHECK(rep.closed());
}

TEST_CASE("load: OFF and PLY round trips of a generated box") {
  const TriangleMesh box = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 2, 3), 3);
  const std::string off = mesh_test::temp_path("box.off");
  write_off(off, box);
  MeshReport rep;
  const TriangleMesh a = load_mesh(off, &rep);
  CHECK(a.num_vertices() == box.num_vertices());
  CHECK(a.num_faces() == box.num_faces());
  CHECK(rep.closed());
  CHECK(a.bounds().max().isApprox(Vec3d(1, 2, 3)));
  const std::string ply = write_text("quad.ply", R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
4 0 1 2 3
)");
  const TriangleMesh q = load_mesh(ply, &rep);
  CHECK(q.num_faces() == 2);
  CHECK(rep.polygons_split == 1);
  CHECK(rep.boundary_edges == 4);
  CHECK(q.total_area() == doctest::Approx(1.0));
}

TEST_CASE("bad mesh: a missing file names the path and assimp's reason") {
  const std::string msg = error_of([] { read_mesh("/nonexistent/dir/part.obj"); });
  CHECK(contains(msg, "/nonexistent/dir/part.obj: cannot read mesh: "));
  CHECK(contains(msg, "Unable to open file"));
}

TEST_CASE("bad mesh: an unreadable file names the path and assimp's reason") {
  const std::string path = write_text("garbage.off", "this is not a mesh\n");
  const std::string msg = error_of([&] { read_mesh(path); });
  CHECK(contains(msg, path + ": cannot read mesh: "));
  CHECK(contains(msg, "OFF"));
}

TEST_CASE("bad mesh: an empty mesh is refused with a message") {
  const std::string empty = write_text("empty.off", "OFF\n0 0 0\n");
  const std::string msg = error_of([&] { read_mesh(empty); });
  CHECK(contains(msg, empty + ": cannot read mesh: "));
  // A file of lines only has vertices and faces but no triangle.
  const std::string lines = write_text("lines.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
  CHECK(error_of([&] { read_mesh(lines); }) == lines + ": the file holds no triangles");
}

TEST_CASE("bad mesh: a non-finite coordinate names the vertex") {
  const std::string nan_off = write_text("nan.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\nnan 1 1\n1 1 0\n3 0 1 2\n4 1 4 3 2\n");
  const std::string msg = error_of([&] { read_mesh(nan_off); });
  CHECK(contains(msg, nan_off + ": vertex 3 has a non-finite coordinate"));
  CHECK(contains(msg, "nan"));
  const std::string inf_ply = write_text("inf.ply", R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 inf
3 0 1 2
3 0 2 3
)");
  CHECK(contains(error_of([&] { read_mesh(inf_ply); }), inf_ply + ": vertex 3 has a non-finite coordinate"));
}
