#include <pybind11/stl.h>

#include "autodt/core/error.h"
#include "autodt/mesh/mesh_report.h"
#include "autodt/mesh/shape_set.h"
#include "bindings.h"
#include "convert.h"

namespace autodt::python {

void bind_mesh(py::module_& m) {
  py::class_<ShapeSet>(m, "ShapeSet",
                       "N shapes sharing one triangle list: the input of training, LFD and transfer.")
      .def(py::init([](const py::object& shapes, const py::object& faces, const py::object& names,
                       const py::object& min_shapes) {
             return make_shape_set(to_vertex_list(shapes, "shapes"), to_faces(faces, "faces"),
                                   names.is_none() ? std::vector<std::string>{} : to_string_list(names, "names"),
                                   ShapeSetOptions{static_cast<int>(to_integer(min_shapes, "min_shapes", 0, 1 << 30))});
           }),
           py::arg("shapes"), py::arg("faces"), py::arg("names") = py::none(), py::arg("min_shapes") = 2,
           "shapes: a list of float32/float64 buffers of x,y,z triples (one per shape, same vertex count);\n"
           "faces: an int buffer of vertex-index triples (0-based), shared by all shapes; names: optional.\n"
           "Raises autodt.Error when the shapes disagree in vertex count, an index is out of range, a\n"
           "coordinate is not finite, or there are fewer than min_shapes shapes.")
      .def_static("load",
                  [](const py::object& path, const py::object& min_shapes) {
                    return load_shape_set(to_path(path, "path"),
                                          ShapeSetOptions{static_cast<int>(to_integer(min_shapes, "min_shapes", 0, 1 << 30))});
                  },
                  py::arg("path"), py::arg("min_shapes") = 2,
                  "Loads a folder of meshes (natural order) or one mesh file.")
      .def("__len__", &ShapeSet::size)
      .def_property_readonly("size", &ShapeSet::size)
      .def_property_readonly("vertex_count", &ShapeSet::vertex_count)
      .def_property_readonly("face_count", [](const ShapeSet& s) { return static_cast<int>(s.F.rows()); })
      .def_property_readonly("names", [](const ShapeSet& s) { return s.names; })
      .def("faces", [](const ShapeSet& s) { return from_faces(s.F); }, "The faces as array('i') of #F*3 indices.")
      .def("shape", [](const ShapeSet& s, const py::object& index) {
             return from_vertices(s.shapes[static_cast<std::size_t>(to_integer(index, "index", 0, s.size() - 1))]);
           },
           py::arg("index"), "Shape `index` as array('f') of #V*3 coordinates.")
      .def("save", [](const ShapeSet& s, const py::object& folder) { save_shape_set(s, to_path(folder, "folder")); },
           py::arg("folder"),
           "Writes every shape as NAME.obj into `folder` (created if needed), all or none of them.\n"
           "Raises autodt.UsageError when a name is not a plain file name.");

  m.def("read_mesh",
        [](const py::object& path) {
          const Mesh mesh = read_mesh(to_path(path, "path"));
          return py::make_tuple(from_vertices(mesh.V), from_faces(mesh.F));
        },
        py::arg("path"), "Reads an OBJ/OFF/PLY/STL file: (vertices array('f'), faces array('i')).");
  m.def("write_obj",
        [](const py::object& path, const py::object& vertices, const py::object& faces) {
          const std::filesystem::path file = to_path(path, "path");
          const MatrixX3d V = to_vertices(vertices, "vertices");
          const MatrixX3i F = to_faces(faces, "faces");
          if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
            throw UsageError("faces: a face refers to a vertex outside 0.." + std::to_string(V.rows() - 1));
          write_obj(file, V, F);
        },
        py::arg("path"), py::arg("vertices"), py::arg("faces"), "Writes an OBJ atomically.");
  m.def("mesh_report",
        [](const py::object& vertices, const py::object& faces) {
          const MeshReport r = mesh_report(to_vertices(vertices, "vertices"), to_faces(faces, "faces"));
          py::dict d;
          d["vertices"] = r.vertices;
          d["faces"] = r.faces;
          d["edges"] = r.edges;
          d["components"] = r.components;
          d["unreferenced_vertices"] = r.unreferenced_vertices;
          d["boundary_edges"] = r.boundary_edges;
          d["nonmanifold_edges"] = r.nonmanifold_edges;
          d["degenerate_faces"] = r.degenerate_faces;
          d["bbox_diagonal"] = r.bbox_diagonal();
          return d;
        },
        py::arg("vertices"), py::arg("faces"),
        "Counts of a mesh: vertices, faces, edges, components, boundary / non-manifold edges, ...");
}

}  // namespace autodt::python
