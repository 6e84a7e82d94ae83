// Meshes, primitives, convex parts, and mesh file IO (CGAL-backed).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <string>
#include <tuple>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/mesh.h"
#include "geometry/mesh_io.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

// Area of the regular n-gon inscribed in a circle of radius r (the cross-section MakeRevolved produces).
double PolygonArea(double r, int n) {
  return 0.5 * n * r * r * std::sin(2.0 * std::numbers::pi / n);
}

void ExpectClosedOutward(const TriMesh& mesh, const std::string& what) {
  const MeshReport report = InspectMesh(mesh);
  EXPECT_TRUE(report.closed) << what;
  EXPECT_TRUE(report.outward) << what;
  EXPECT_NEAR(report.volume, SignedVolume(mesh), 1e-12) << what;
}

// No two vertices at the same position, no face with zero area.
void ExpectClean(const TriMesh& mesh, const std::string& what) {
  std::set<std::tuple<double, double, double>> seen;
  for (int i = 0; i < mesh.NumVertices(); ++i) {
    EXPECT_TRUE(seen.emplace(mesh.V(0, i), mesh.V(1, i), mesh.V(2, i)).second)
        << what << ": duplicate vertex " << i;
  }
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    const Vec3 a = mesh.V.col(mesh.F(0, f)), b = mesh.V.col(mesh.F(1, f)), c = mesh.V.col(mesh.F(2, f));
    EXPECT_GT((b - a).cross(c - a).norm(), 1e-12) << what << ": degenerate face " << f;
  }
}

TEST(ShapeTest, BoxIsClosedWithExactVolumeAndBounds) {
  const TriMesh box = MakeBox(Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(box.NumVertices(), 8);
  EXPECT_EQ(box.NumFaces(), 12);
  ExpectClosedOutward(box, "box");
  ExpectClean(box, "box");
  EXPECT_NEAR(SignedVolume(box), 0.006, 1e-16);
  EXPECT_NEAR(SurfaceArea(box), 2 * (0.02 + 0.03 + 0.06), 1e-15);
  EXPECT_TRUE(box.Bounds().min().isApprox(Vec3(-0.05, -0.1, -0.15)));
  EXPECT_TRUE(box.Bounds().max().isApprox(Vec3(0.05, 0.1, 0.15)));
}

TEST(ShapeTest, SphereVerticesLieOnTheSphere) {
  const double r = 0.1;
  for (int s : {0, 2, 6}) {
    const TriMesh sphere = MakeSphere(r, s);
    EXPECT_EQ(sphere.NumVertices(), 10 * (1 << (2 * s)) + 2);
    EXPECT_EQ(sphere.NumFaces(), 20 * (1 << (2 * s)));
    for (int i = 0; i < sphere.NumVertices(); ++i) ASSERT_NEAR(sphere.V.col(i).norm(), r, 1e-12) << i;
    ExpectClosedOutward(sphere, "sphere " + std::to_string(s));
  }
  // Inscribed polytope: smaller than the ball, converging to it.
  const double ball = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double v3 = SignedVolume(MakeSphere(r, 3)), v6 = SignedVolume(MakeSphere(r, 6));
  EXPECT_LT(v3, v6);
  EXPECT_LT(v6, ball);
  EXPECT_NEAR(v3, ball, 0.01 * ball);
  EXPECT_NEAR(v6, ball, 2e-4 * ball);
  ExpectClean(MakeSphere(r, 3), "sphere");
}

TEST(ShapeTest, RevolvedSolidsMatchPolygonalClosedForms) {
  const double r = 0.04, h = 0.1;
  for (int n : {3, 16, 32}) {
    const TriMesh cylinder = MakeCylinder(r, h, n);
    ExpectClosedOutward(cylinder, "cylinder");
    ExpectClean(cylinder, "cylinder");
    EXPECT_NEAR(SignedVolume(cylinder), PolygonArea(r, n) * h, 1e-15);
    EXPECT_NEAR(cylinder.Bounds().min().z(), -0.5 * h, 1e-16);
    EXPECT_NEAR(cylinder.Bounds().max().z(), 0.5 * h, 1e-16);

    const TriMesh cone = MakeCone(r, h, n);
    ExpectClosedOutward(cone, "cone");
    ExpectClean(cone, "cone");
    EXPECT_NEAR(SignedVolume(cone), PolygonArea(r, n) * h / 3.0, 1e-15);
    EXPECT_EQ(cone.Bounds().min().z(), 0.0);

    const double a1 = PolygonArea(r, n), a2 = PolygonArea(0.5 * r, n);
    const TriMesh frustum = MakeFrustum(r, 0.5 * r, h, n);
    ExpectClosedOutward(frustum, "frustum");
    ExpectClean(frustum, "frustum");
    EXPECT_NEAR(SignedVolume(frustum), h / 3.0 * (a1 + a2 + std::sqrt(a1 * a2)), 1e-15);
  }
  EXPECT_NEAR(SignedVolume(MakeCylinder(r, h, 256)), std::numbers::pi * r * r * h,
              1e-3 * std::numbers::pi * r * r * h);
}

TEST(ShapeTest, CapsuleIsClosedAndNearTheClosedForm) {
  const double r = 0.03, length = 0.1;
  const TriMesh capsule = MakeCapsule(r, length, 64);
  ExpectClosedOutward(capsule, "capsule");
  ExpectClean(capsule, "capsule");
  const double exact = std::numbers::pi * r * r * length + 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_LT(SignedVolume(capsule), exact);
  EXPECT_NEAR(SignedVolume(capsule), exact, 0.01 * exact);
  EXPECT_NEAR(capsule.Bounds().max().z(), 0.5 * length + r, 1e-15);
  EXPECT_NEAR(capsule.Bounds().min().z(), -0.5 * length - r, 1e-15);
  ExpectClosedOutward(MakeCapsule(r, 0.0, 24), "capsule of length 0");
}

TEST(ShapeTest, RevolvedProfileWithoutPolesIsATorusLikeRing) {
  // A square profile away from the axis: a thick-walled tube, closed, with volume 2 pi r_c A (Pappus, for
  // the polygonal ring: the annulus of two n-gons times the height).
  const int n = 24;
  const TriMesh ring = MakeRevolved({{0.02, 0.0}, {0.03, 0.0}, {0.03, 0.01}, {0.02, 0.01}}, n);
  ExpectClosedOutward(ring, "ring");
  ExpectClean(ring, "ring");
  EXPECT_NEAR(SignedVolume(ring), (PolygonArea(0.03, n) - PolygonArea(0.02, n)) * 0.01, 1e-16);
}

TEST(ShapeTest, RejectsBadArguments) {
  EXPECT_THROW(MakeBox(Vec3(-0.1, 0.1, 0.1)), InputError);
  EXPECT_THROW(MakeCylinder(0.1, 0.1, 2), InputError);
  EXPECT_THROW(MakeSphere(0.0), InputError);
  EXPECT_THROW(MakeRevolved({{0.0, 0.0}, {0.1, 0.0}}), InputError);
  EXPECT_THROW(MakeRevolved({{0.0, 0.0}, {-0.1, 0.0}, {0.0, 0.1}}), InputError);
}

TEST(MeshTest, AppendTransformedAndBounds) {
  TriMesh mesh = MakeBox(Vec3(1, 1, 1));
  mesh.Append(MakeBox(Vec3(1, 1, 1)), MakePose(Vec3(3, 0, 0)));
  EXPECT_EQ(mesh.NumVertices(), 16);
  EXPECT_EQ(mesh.NumFaces(), 24);
  EXPECT_EQ(mesh.F.maxCoeff(), 15);
  EXPECT_NEAR(SignedVolume(mesh), 2.0, 1e-15);
  EXPECT_TRUE(mesh.Bounds().min().isApprox(Vec3(-0.5, -0.5, -0.5)));
  EXPECT_TRUE(mesh.Bounds().max().isApprox(Vec3(3.5, 0.5, 0.5)));
  const TriMesh moved = mesh.Transformed(YawPose(0, 0, 1, 0.5 * std::numbers::pi));
  EXPECT_NEAR(SignedVolume(moved), 2.0, 1e-12);
  EXPECT_NEAR(moved.Bounds().max().y(), 3.5, 1e-12);
  EXPECT_TRUE(TriMesh().Bounds().isEmpty());
}

TEST(MeshTest, SignedVolumeIsNegativeWhenFlipped) {
  TriMesh box = MakeBox(Vec3(1, 2, 3));
  box.F.row(1).swap(box.F.row(2));
  EXPECT_NEAR(SignedVolume(box), -6.0, 1e-14);
  const MeshReport report = InspectMesh(box);
  EXPECT_TRUE(report.closed);
  EXPECT_FALSE(report.outward);
}

TEST(MeshTest, InspectReportsAnOpenMesh) {
  TriMesh box = MakeBox(Vec3(1, 1, 1));
  box.F.conservativeResize(3, 11);
  const MeshReport report = InspectMesh(box);
  EXPECT_FALSE(report.closed);
  EXPECT_FALSE(report.outward);
  EXPECT_NEAR(report.area, 5.5, 1e-12);
  TriMesh two = MakeBox(Vec3(1, 1, 1));
  two.Append(MakeBox(Vec3(1, 1, 1)), MakePose(Vec3(0.5, 0, 0)));  // overlapping components
  EXPECT_TRUE(InspectMesh(two, true).self_intersecting);
  EXPECT_FALSE(InspectMesh(MakeBox(Vec3(1, 1, 1)), true).self_intersecting);
}

TEST(MeshTest, CheckMeshValidNamesTheProblem) {
  EXPECT_THROW(CheckMeshValid(TriMesh(), "empty"), InputError);
  TriMesh bad = MakeBox(Vec3(1, 1, 1));
  bad.F(2, 5) = 8;
  try {
    CheckMeshValid(bad, "my_mesh");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("my_mesh: face 5"), std::string::npos) << e.what();
  }
  TriMesh nan = MakeBox(Vec3(1, 1, 1));
  nan.V(1, 3) = std::nan("");
  EXPECT_THROW(CheckMeshValid(nan, "nan"), InputError);
  EXPECT_NO_THROW(CheckMeshValid(MakeBox(Vec3(1, 1, 1)), "box"));
}

TEST(MeshTest, ConvexPartPlanesAndContainment) {
  const ConvexPart box = ConvexPart::FromHull(MakeBox(Vec3(0.2, 0.4, 0.6)));
  EXPECT_EQ(box.planes.cols(), 6);  // 12 triangles, coplanar pairs merged
  for (int j = 0; j < box.planes.cols(); ++j) EXPECT_NEAR(box.planes.col(j).head<3>().norm(), 1.0, 1e-15);
  EXPECT_NEAR(box.PlaneDistance(Vec3::Zero()), -0.1, 1e-15);
  EXPECT_NEAR(box.PlaneDistance(Vec3(0.3, 0, 0)), 0.2, 1e-15);
  EXPECT_TRUE(box.Contains(Vec3(0.09, 0.19, 0.29)));
  EXPECT_FALSE(box.Contains(Vec3(0.09, 0.19, 0.29), 0.02));
  EXPECT_FALSE(box.Contains(Vec3(0.11, 0, 0)));
  EXPECT_TRUE(box.Contains(Vec3(0.11, 0, 0), -0.02));
  EXPECT_FALSE(ConvexPart().Contains(Vec3::Zero()));

  const ConvexPart cylinder = ConvexPart::FromHull(MakeCylinder(0.1, 0.2, 16));
  EXPECT_EQ(cylinder.planes.cols(), 18);  // 16 sides (two triangles each) + 2 caps (16 fan triangles each)
}

TEST(MeshTest, ConvexHullOfCubeCornersAndInteriorPoints) {
  Eigen::Matrix3Xd points(3, 8 + 100);
  points.leftCols(8) = MakeBox(Vec3(1, 1, 1)).V;
  Rng rng(7);
  for (int i = 8; i < points.cols(); ++i)
    points.col(i) << rng.Uniform(-0.49, 0.49), rng.Uniform(-0.49, 0.49), rng.Uniform(-0.49, 0.49);
  const TriMesh hull = ConvexHull(points);
  EXPECT_EQ(hull.NumVertices(), 8);
  ExpectClosedOutward(hull, "hull");
  EXPECT_NEAR(SignedVolume(hull), 1.0, 1e-14);

  Eigen::Matrix3Xd flat(3, 5);
  flat << 0, 1, 0, 1, 0.5, 0, 0, 1, 1, 0.5, 0, 0, 0, 0, 0;
  EXPECT_THROW(ConvexHull(flat), InputError);
  EXPECT_THROW(ConvexHull(points.leftCols(3)), InputError);
}

// ---- mesh files ---------------------------------------------------------------------------------------

class MeshIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("wts_mesh_io_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path Path(const std::string& name) const { return dir_ / name; }
  void WriteBytes(const std::filesystem::path& file, const std::string& bytes) const {
    std::ofstream(file, std::ios::binary) << bytes;
  }
  // Expects ReadMesh(file) to throw InputError naming the file.
  static void ExpectReadError(const std::filesystem::path& file) {
    try {
      ReadMesh(file);
      ADD_FAILURE() << file << ": no throw";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(file.filename().string()), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }

  std::filesystem::path dir_;
};

// A mesh whose coordinates need all 17 digits.
TriMesh TestMesh() {
  return MakeCylinder(0.05, 0.1, 16)
      .Transformed(MakePose(Vec3(1.0 / 3.0, std::sqrt(2.0), -std::numbers::pi)));
}

TEST_F(MeshIoTest, RoundTripsIndexedFormatsExactly) {
  const TriMesh mesh = TestMesh();
  for (const char* name : {"m.obj", "m.off", "m.ply", "M.OBJ"}) {
    WriteMesh(mesh, Path(name));
    const TriMesh back = ReadMesh(Path(name));
    ASSERT_EQ(back.NumVertices(), mesh.NumVertices()) << name;
    ASSERT_EQ(back.NumFaces(), mesh.NumFaces()) << name;
    EXPECT_EQ((back.V - mesh.V).cwiseAbs().maxCoeff(), 0.0) << name;
    EXPECT_EQ(back.F, mesh.F) << name;
    EXPECT_NEAR(SignedVolume(back), SignedVolume(mesh), 1e-15) << name;
  }
}

TEST_F(MeshIoTest, RoundTripsStlMergingItsPoints) {
  const TriMesh mesh = TestMesh();
  WriteMesh(mesh, Path("m.stl"));
  const TriMesh back = ReadMesh(Path("m.stl"));
  EXPECT_EQ(back.NumFaces(), mesh.NumFaces());
  EXPECT_EQ(back.NumVertices(), mesh.NumVertices());  // STL repeats each point per triangle: merged on read
  EXPECT_NEAR(SignedVolume(back), SignedVolume(mesh), 1e-12);
  const MeshReport report = InspectMesh(back);
  EXPECT_TRUE(report.closed && report.outward);
}

TEST_F(MeshIoTest, ReadOrientsAnInsideOutMeshOutward) {
  TriMesh flipped = MakeBox(Vec3(1, 2, 3));
  flipped.F.row(1).swap(flipped.F.row(2));
  WriteMesh(flipped, Path("flipped.off"));
  EXPECT_NEAR(SignedVolume(ReadMesh(Path("flipped.off"))), 6.0, 1e-12);
}

TEST_F(MeshIoTest, TriangulatesPolygons) {
  WriteBytes(Path("cube.off"),
             "OFF\n8 6 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n"
             "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n");
  const TriMesh cube = ReadMesh(Path("cube.off"));
  EXPECT_EQ(cube.NumFaces(), 12);
  EXPECT_NEAR(SignedVolume(cube), 1.0, 1e-15);
}

TEST_F(MeshIoTest, MergesAnUnindexedSoupIntoAClosedMesh) {
  // Every triangle with its own three vertices (as exporters write at UV seams): merged on read.
  const TriMesh box = MakeBox(Vec3(1, 2, 3));
  std::string obj;
  for (int f = 0; f < box.NumFaces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = box.V.col(box.F(k, f));
      obj += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
    }
    obj += "f " + std::to_string(3 * f + 1) + " " + std::to_string(3 * f + 2) + " " +
           std::to_string(3 * f + 3) + "\n";
  }
  WriteBytes(Path("soup.obj"), obj);
  const TriMesh back = ReadMesh(Path("soup.obj"));
  EXPECT_EQ(back.NumVertices(), 8);
  EXPECT_EQ(back.NumFaces(), 12);
  const MeshReport report = InspectMesh(back);
  EXPECT_TRUE(report.closed && report.outward);
  EXPECT_NEAR(report.volume, 6.0, 1e-12);
}

TEST_F(MeshIoTest, MalformedFilesThrowInputErrorNamingTheFile) {
  Rng rng(42);
  for (const char* ext : {".obj", ".off", ".ply", ".stl"}) {
    for (int trial = 0; trial < 5; ++trial) {
      std::string bytes(static_cast<size_t>(rng.UniformInt(1, 4000)), '\0');
      for (char& c : bytes) c = static_cast<char>(rng.UniformInt(0, 255));
      const auto file = Path("garbage" + std::to_string(trial) + ext);
      WriteBytes(file, bytes);
      ExpectReadError(file);
    }
    const auto empty = Path(std::string("empty") + ext);
    WriteBytes(empty, "");
    ExpectReadError(empty);
    // A valid file cut in the middle of its data.
    const auto whole = Path(std::string("whole") + ext);
    WriteMesh(TestMesh(), whole);
    std::ifstream in(whole, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto truncated = Path(std::string("truncated") + ext);
    WriteBytes(truncated, text.substr(0, text.size() / 3));
    if (std::string(ext) != ".obj") ExpectReadError(truncated);  // a cut OBJ is a valid OBJ of fewer faces
    ExpectReadError(Path(std::string("missing") + ext));
  }
  WriteBytes(Path("range.off"), "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 7\n");
  ExpectReadError(Path("range.off"));
  WriteBytes(Path("range.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  ExpectReadError(Path("range.obj"));
  WriteBytes(Path("nan.obj"), "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ExpectReadError(Path("nan.obj"));
  WriteBytes(Path("huge.off"), "OFF\n2000000000 2000000000 0\n0 0 0\n");
  ExpectReadError(Path("huge.off"));
  // Counts the file cannot hold must not turn into giant allocations (ASan caught CGAL sizing arrays from
  // them).
  WriteBytes(Path("huge.ply"),
             "ply\nformat ascii 1.0\nelement vertex 3000000000\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n");
  ExpectReadError(Path("huge.ply"));
  WriteBytes(Path("huge.stl"),
             std::string(80, 'x') + std::string("\xff\xff\xff\x7f", 4) + std::string(50, '\0'));
  ExpectReadError(Path("huge.stl"));
  // Found by the fuzz targets: a face count or index CGAL's OFF reader converts without a range check
  // (undefined behaviour), a PLY property before any element (CGAL indexed an empty list), an OBJ face of
  // two vertices (the Surface_mesh built from it looped forever). A coloured OFF face still reads.
  const std::string tetra = "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  WriteBytes(Path("count.off"), tetra + "38888888888888888888888888888 0 1 2\n");
  ExpectReadError(Path("count.off"));
  WriteBytes(Path("negative.off"), tetra + "3 0 -1 2\n");
  ExpectReadError(Path("negative.off"));
  WriteBytes(Path("long_face.off"), tetra + "1000000 0 1 2\n");  // CGAL sized the face before reading it
  ExpectReadError(Path("long_face.off"));
  WriteBytes(Path("coloured.off"), tetra.substr(0, 4) + "4 4 0\n" + tetra.substr(10) +
                                       "3 0 2 1 0.5 0.5 0.5\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  EXPECT_EQ(ReadMesh(Path("coloured.off")).F.cols(), 4);
  WriteBytes(Path("early_property.ply"), "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
  ExpectReadError(Path("early_property.ply"));
  WriteBytes(Path("garbled.ply"), "ply\nformat ascii 0\nelement 0.05 -1.02\nend_header\n");  // CGAL looped
  ExpectReadError(Path("garbled.ply"));
  WriteBytes(Path("endless.ply"), "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  ExpectReadError(Path("endless.ply"));
  // CGAL sized a PLY list from its count before reading it (gigabytes for a corrupt binary count), and took
  // a negative ASCII count as a huge size: the body is walked first.
  const std::string ply_header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  WriteBytes(Path("list_ok.ply"), ply_header + "3 0 1 2\n");
  EXPECT_EQ(ReadMesh(Path("list_ok.ply")).F.cols(), 1);
  // At the end of the stream CGAL returned a list count it never wrote (uninitialised: a huge list).
  WriteBytes(Path("list_missing.ply"), ply_header);
  ExpectReadError(Path("list_missing.ply"));
  WriteBytes(Path("list_negative.ply"), ply_header + "-1 0 1 2\n");
  ExpectReadError(Path("list_negative.ply"));
  WriteBytes(Path("list_wide.ply"), ply_header + "300 0 1 2\n");  // CGAL wrapped it to 44
  ExpectReadError(Path("list_wide.ply"));
  WriteBytes(Path("list_fraction.ply"), ply_header + "3 0 1.5 2\n");
  ExpectReadError(Path("list_fraction.ply"));
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  binary += std::string(36, '\0');               // three vertices at the origin
  binary += std::string("\xff\xff\xff\x7f", 4);  // a list of 2^31 - 1 items
  binary += std::string(12, '\0');
  WriteBytes(Path("list_huge.ply"), binary);
  ExpectReadError(Path("list_huge.ply"));
  WriteBytes(Path("float_count.ply"),
             "ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n3 0 1 2\n");
  ExpectReadError(Path("float_count.ply"));
  // CGAL's texture reader indexed a line by a colour count it computes only for coloured files.
  WriteBytes(Path("textured.off"), "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n");
  ExpectReadError(Path("textured.off"));
  WriteBytes(Path("binary_keyword.off"), "OFF\nBINARY.05\n");  // CGAL read the letters as BINARY
  ExpectReadError(Path("binary_keyword.off"));
  WriteBytes(Path("huge_count.off"), "OFF\n5000000000000000000000000 1 0\n0 0 0\n");  // printed, not cast
  ExpectReadError(Path("huge_count.off"));
  WriteBytes(Path("two.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n");
  ExpectReadError(Path("two.obj"));
  // CGAL's OFF reader walks lines after the counts, not the counts' line: edges glued to the first vertex
  // shifted the faces by one line past a line-based check, and a face count of 1e17 reached its resize.
  WriteBytes(Path("shifted.off"), "OFF\n4 1 0 0 0 0\n1 0 0\n0 1 0\n0 0 1\n100000000000000000 0 1 2\n");
  ExpectReadError(Path("shifted.off"));
  WriteBytes(Path("negative_count.off"), "OFF\n-5 1 0\n0 0 0\n3 0 1 2\n");
  ExpectReadError(Path("negative_count.off"));
  WriteBytes(Path("binary.off"), "OFF BINARY\n");
  ExpectReadError(Path("binary.off"));
  // CGAL's header parser estimated a halfedge count in int from counts like these (undefined behaviour).
  WriteBytes(Path("huge_counts.off"), "OFF\n1500000000 1500000000 0\n0 0 0\n");
  ExpectReadError(Path("huge_counts.off"));
  WriteBytes(Path("huge_edges.off"), "OFF\n1 1 2000000000\n0 0 0\n1 0\n");
  ExpectReadError(Path("huge_edges.off"));
  WriteBytes(Path("homogeneous.off"), "4OFF\n4 1 0\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n3 0 1 2\n");
  ExpectReadError(Path("homogeneous.off"));
  // A coloured (COFF) file: CGAL read a colour a later line did not have (out of bounds) and converted
  // colour values to unsigned char unchecked. Consistent, in-range colours read.
  const std::string coff = "COFF\n4 4 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n0 0 1 9 9 9\n";
  const std::string faces = "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  WriteBytes(Path("coff.off"), coff + faces);
  EXPECT_EQ(ReadMesh(Path("coff.off")).F.cols(), 4);
  WriteBytes(Path("fraction.off"),
             "COFF\n4 4 0\n0 0 0 .5 .5 .5 1\n1 0 0 0 1 .2 1\n0 1 0 0 0 .1 1\n"
             "0 0 1 .3 .3 .3 1\n" +
                 faces);
  EXPECT_EQ(ReadMesh(Path("fraction.off")).F.cols(), 4);
  WriteBytes(Path("missing_colour.off"), "COFF\n4 4 0\n0 0 0 255 0 0\n1 0 0\n0 1 0\n0 0 1\n" + faces);
  ExpectReadError(Path("missing_colour.off"));
  WriteBytes(Path("colour_range.off"),
             "COFF\n4 4 0\n0 0 0 300 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n"
             "0 0 1 0 0 0\n" +
                 faces);
  ExpectReadError(Path("colour_range.off"));
  WriteBytes(Path("colour_index.off"), coff + "3 0 2 1 1e300\n3 0 1 3 1\n3 0 3 2 1\n3 1 2 3 1\n");
  ExpectReadError(Path("colour_index.off"));
  WriteBytes(Path("noff.off"), "NOFF\n4 4 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n0 0 1 0 0 1\n" + faces);
  EXPECT_EQ(ReadMesh(Path("noff.off")).F.cols(), 4);
  WriteBytes(Path("mesh.xyz"), "v 0 0 0\n");
  ExpectReadError(Path("mesh.xyz"));
  ExpectReadError(dir_ / "folder.obj");  // missing
  std::filesystem::create_directories(dir_ / "dir.obj");
  ExpectReadError(dir_ / "dir.obj");
}

// Polygons are triangulated by CGAL's hole filling over their own vertices (a fan only past 16 vertices):
// correct for a non-convex face, where a fan from a vertex that does not see the others covers area outside
// the face; and near-degenerate faces the fuzz targets made, on which PMP::triangulate_faces looped or
// crashed, read.
TEST_F(MeshIoTest, TriangulatesNonConvexAndNearDegeneratePolygons) {
  // An L of area 3, its ring starting at (2, 1): the fan from there would cover (1.2, 1.8), outside the L.
  WriteBytes(Path("l.obj"), "v 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\nf 1 2 3 4 5 6\n");
  const TriMesh l = ReadMesh(Path("l.obj"));
  ASSERT_EQ(l.F.cols(), 4);
  double area = 0;
  for (Eigen::Index f = 0; f < l.F.cols(); ++f) {
    const Eigen::Vector3d a = l.V.col(l.F(0, f)), b = l.V.col(l.F(1, f)), c = l.V.col(l.F(2, f));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    area += 0.5 * n.norm();
    EXPECT_GT(n.z(), 0) << "face " << f << " keeps the polygon's orientation";
  }
  EXPECT_NEAR(area, 3.0, 1e-12);
  const std::string near_degenerate[] = {
      "v 0.00050000001 4 2\nf 6 8 1 7 3\nf 2 4 8\nv -0.050000000000000003 0.229999999999999999 0.02\n"
      "v 0.050000000000000003 0.029999999999999999 0.0999999999999\n"
      "v 0.050000000000000003 0.029999999999999999 -0.02\n"
      "v -0.050000000000000003 -0.029999999999999999 0.02\nv 0.050000000000000.03 0.02\n"
      "v -0.050000000000000003 0.029999999999999999 0.02\nv 0.050000000000000004 0.029999999999999999 0.22",
      "v 0.000500000000000.03 -0.029999999>99999999 0.02\nv -0.050000000000080003 0.229999999999999999 0.02\n"
      "v 0.050000000000000003 0.029999999999999999 0.0999999999999 -0.52\n"
      "v 0.050000000000000003 0.029999999999999999 -0.02\nv -0.050000000000000003 -0.029999999999999999 "
      "0.02\n"
      "v 0.050000000000000.03 -0.029999999499999999 0.02\nv -0.050000000000000003 0.029999999999999999 0.02\n"
      "v 0.050000000000000013 0.029999999199999999 0.02\nf  5 6 8 1 7 3\nf  2 4 8"};
  for (const std::string& text : near_degenerate) {
    WriteBytes(Path("near_degenerate.obj"), text);
    EXPECT_GT(ReadMesh(Path("near_degenerate.obj")).F.cols(), 0);
  }
}

TEST_F(MeshIoTest, WriteErrors) {
  EXPECT_THROW(WriteMesh(TestMesh(), Path("mesh.xyz")), InputError);
  EXPECT_THROW(WriteMesh(TriMesh(), Path("empty.obj")), InputError);
  try {
    WriteMesh(TestMesh(), Path("no_such_folder") / "m.obj");
    FAIL() << "no throw";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("m.obj"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wts
