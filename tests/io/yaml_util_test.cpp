#include "io/yaml_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "io/io_test_util.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::TempDir;
using test::write_file;

TEST(YamlUtil, OpenCvHeaderDocumentMarkerAndMatrixTag) {
  TempDir dir;
  const std::string path = dir.file("opencv.yaml");
  write_file(path,
             "%YAML:1.0\n"
             "---\n"
             "camera_matrix: !!opencv-matrix\n"
             "   rows: 3\n"
             "   cols: 3\n"
             "   dt: d\n"
             "   data: [ 4.5865400000000000e+02, 0., 3.6721500000000000e+02, 0.,\n"
             "       4.5729600000000000e+02, 2.4837500000000000e+02, 0., 0., 1. ]\n"
             "image_width: 752\n"
             "name: \"left camera\"\n");
  const YamlNode root = load_yaml_file(path);
  const Eigen::MatrixXd K = root.child("camera_matrix").as_matrix(3, 3);
  EXPECT_DOUBLE_EQ(K(0, 0), 458.654);
  EXPECT_DOUBLE_EQ(K(0, 2), 367.215);
  EXPECT_DOUBLE_EQ(K(1, 1), 457.296);
  EXPECT_DOUBLE_EQ(K(2, 2), 1.0);
  EXPECT_EQ(root.get_int("image_width"), 752);
  EXPECT_EQ(root.get_string("name"), "left camera");
  // Line numbers still count the (blanked) %YAML line.
  EXPECT_EQ(root.child("image_width").line(), 9);
}

TEST(YamlUtil, MatrixForms) {
  const YamlNode root = parse_yaml_text(
      "nested: [[1, 2], [3, 4]]\n"
      "flat: [1, 2, 3, 4]\n"
      "map: {rows: 2, cols: 2, data: [1, 2, 3, 4]}\n"
      "short: [1, 2, 3]\n"
      "wrong_shape: {rows: 2, cols: 3, data: [1, 2, 3, 4, 5, 6]}\n",
      "m.yaml");
  Eigen::Matrix2d expected;
  expected << 1, 2, 3, 4;
  EXPECT_EQ(root.child("nested").as_matrix(2, 2), Eigen::MatrixXd(expected));
  EXPECT_EQ(root.child("flat").as_matrix(2, 2), Eigen::MatrixXd(expected));
  EXPECT_EQ(root.child("map").as_matrix(2, 2), Eigen::MatrixXd(expected));
  const InputError e1 = expect_input_error([&] { root.child("short").as_matrix(2, 2); });
  EXPECT_NE(std::string(e1.what()).find("short"), std::string::npos) << e1.what();
  EXPECT_EQ(e1.line(), 4);
  const InputError e2 = expect_input_error([&] { root.child("wrong_shape").as_matrix(2, 2); });
  EXPECT_NE(std::string(e2.what()).find("rows: 2, cols: 3"), std::string::npos) << e2.what();
}

TEST(YamlUtil, MissingFileNamesIt) {
  const InputError e = expect_input_error([] { load_yaml_file("/nonexistent/dir/calib.yaml"); });
  EXPECT_EQ(e.file(), "/nonexistent/dir/calib.yaml");
  EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos);
}

TEST(YamlUtil, MalformedYamlGivesFileAndLine) {
  TempDir dir;
  const std::string path = dir.file("bad.yaml");
  write_file(path, "a: 1\nb: [1, 2\nc: 3\n");
  const InputError e = expect_input_error([&] { load_yaml_file(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_GT(e.line(), 0);
  EXPECT_NE(std::string(e.what()).find("malformed YAML"), std::string::npos) << e.what();
}

TEST(YamlUtil, MissingKeyNamesThePath) {
  const YamlNode root = parse_yaml_text("cam0:\n  intrinsics: [1, 2, 3, 4]\n", "c.yaml");
  const InputError e = expect_input_error([&] { root.child("cam0").child("resolution"); });
  EXPECT_EQ(e.file(), "c.yaml");
  EXPECT_NE(std::string(e.what()).find("missing key 'cam0.resolution'"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 2);  // the map that lacks it
  EXPECT_FALSE(root.child("cam0").has("resolution"));
  EXPECT_FALSE(root.child("cam0").optional_child("resolution").has_value());
}

TEST(YamlUtil, WrongTypesAndLengths) {
  const YamlNode root = parse_yaml_text(
      "num: abc\nseq: [1, 2, 3]\nint: 2.5\nflag: maybe\nmap: {a: 1}\nintegral: 752.0\nplus: +3\n", "t.yaml");
  auto what = [](const InputError& e) { return std::string(e.what()); };
  EXPECT_NE(what(expect_input_error([&] { root.child("num").as_double(); })).find("num: expected a number, got 'abc'"),
            std::string::npos);
  EXPECT_NE(what(expect_input_error([&] { root.child("seq").as_doubles(4); })).find("seq: expected 4 values, got 3"),
            std::string::npos);
  EXPECT_NE(what(expect_input_error([&] { root.child("int").as_int(); })).find("expected an integer"), std::string::npos);
  EXPECT_NE(what(expect_input_error([&] { root.child("flag").as_bool(); })).find("true or false"), std::string::npos);
  EXPECT_NE(what(expect_input_error([&] { root.child("map").as_double(); })).find("got a map"), std::string::npos);
  EXPECT_NE(what(expect_input_error([&] { root.child("seq").as_string(); })).find("got a sequence"), std::string::npos);
  EXPECT_EQ(root.child("integral").as_int(), 752);
  EXPECT_EQ(root.child("plus").as_int(), 3);
  EXPECT_EQ(root.child("seq").at(2).key_path(), "seq[2]");
  const InputError e = expect_input_error([&] { root.child("seq").at(3); });
  EXPECT_NE(what(e).find("out of range"), std::string::npos);
}

TEST(YamlUtil, NanAndInfinityAreRejected) {
  const YamlNode root = parse_yaml_text("a: .nan\nb: nan\nc: [1, .NaN]\nd: .inf\ne: 1e999\n", "n.yaml");
  for (const char* key : {"a", "b"}) {
    const InputError e = expect_input_error([&] { root.child(key).as_double(); });
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
  }
  const InputError e = expect_input_error([&] { root.child("c").as_doubles(); });
  EXPECT_NE(std::string(e.what()).find("c[1]: value is NaN"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(expect_input_error([&] { root.child("d").as_double(); }).what()).find("infinite"),
            std::string::npos);
  EXPECT_NE(std::string(expect_input_error([&] { root.child("e").as_double(); }).what()).find("out of range"),
            std::string::npos);
}

TEST(YamlUtil, CheckKeysCatchesTyposAndDuplicates) {
  const YamlNode root = parse_yaml_text("alpha: 1\nbetta: 2\n", "k.yaml");
  const InputError e = expect_input_error([&] { root.check_keys({"alpha", "beta"}); });
  EXPECT_NE(std::string(e.what()).find("unknown key 'betta'"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("alpha, beta"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 2);
  EXPECT_NO_THROW(root.check_keys({"alpha", "betta"}));
  // yaml-cpp keeps both entries of a repeated key and lookups see the first: loading rejects it.
  const InputError d = expect_input_error([] { parse_yaml_text("a:\n  alpha: 1\n  alpha: 2\n", "d.yaml"); });
  EXPECT_EQ(d.line(), 3);
  EXPECT_NE(std::string(d.what()).find("'a.alpha'"), std::string::npos) << d.what();
  EXPECT_NE(std::string(d.what()).find("given twice"), std::string::npos) << d.what();
}

TEST(YamlUtil, EmptyFileIsAnEmptyDocument) {
  const YamlNode root = parse_yaml_text("", "empty.yaml");
  EXPECT_TRUE(root.is_null());
  EXPECT_FALSE(root.has("x"));
  const InputError e = expect_input_error([&] { root.child("x"); });
  EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos);
}

TEST(YamlUtil, FormatDoubleExactRoundTripsBitExactly) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int i = 0; i < 2000; ++i) {
    const double v = std::ldexp(mantissa(rng), exponent(rng));
    const std::string text = format_double_exact(v);
    const YamlNode node = parse_yaml_text("v: " + text + "\n", "r.yaml");
    const double back = node.child("v").as_double();
    ASSERT_EQ(std::memcmp(&v, &back, sizeof(double)), 0) << text;
    ASSERT_NE(text.find('.'), std::string::npos) << text;  // YAML 1.1 readers need the dot
  }
  EXPECT_EQ(format_double_exact(458.654), "458.654");
  EXPECT_EQ(format_double_exact(1.0), "1.0");
  EXPECT_EQ(format_double_exact(1e-5), "1.0e-05");
  EXPECT_EQ(format_flow_sequence({1.5, -2.0}), "[1.5, -2.0]");
}

TEST(YamlUtil, QuotingKeepsStringsStrings) {
  for (const std::string s : {"plain", "/cam0/image_raw", "two words", "yes", "a: b", "", "-x", "quote\"d"}) {
    const YamlNode node = parse_yaml_text("s: " + yaml_quote(s) + "\n", "q.yaml");
    EXPECT_EQ(node.child("s").as_string(), s) << yaml_quote(s);
  }
  EXPECT_EQ(yaml_quote("/cam0/image_raw"), "/cam0/image_raw");
}

}  // namespace
}  // namespace geoflow
