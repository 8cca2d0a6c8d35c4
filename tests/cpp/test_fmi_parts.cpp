// The FMU runtime's parts that a host never sees directly: the resource URI
// and the plant description (what export_fmu writes into resources/).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "bb/fmi/plant_description.hpp"
#include "bb/fmi/resource_uri.hpp"

namespace {

std::string error_of(const std::string& text) {
  try {
    bb::fmi::parse_plant_description(text, "plant.txt");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ResourceUri, DecodesPercentEscapesAndTheFileUriForms) {
  EXPECT_EQ(bb::fmi::resource_path("file:///tmp/my%20fmu/100%25/resources/"), "/tmp/my fmu/100%/resources");
  EXPECT_EQ(bb::fmi::resource_path("file://localhost/tmp/r"), "/tmp/r");
  EXPECT_EQ(bb::fmi::resource_path("file:/tmp/r"), "/tmp/r");
  EXPECT_EQ(bb::fmi::resource_path("file:///tmp/%C3%A9t%C3%A9"), "/tmp/\xC3\xA9t\xC3\xA9");
}

TEST(ResourceUri, RejectsWhatIsNotALocalFile) {
  EXPECT_THROW(bb::fmi::resource_path("http://example.org/r"), std::invalid_argument);
  EXPECT_THROW(bb::fmi::resource_path("file://server/share/r"), std::invalid_argument);
  EXPECT_THROW(bb::fmi::resource_path("file:///tmp/bad%2"), std::invalid_argument);
  EXPECT_THROW(bb::fmi::resource_path("file:///tmp/bad%zz"), std::invalid_argument);
  EXPECT_THROW(bb::fmi::resource_path("file:relative/r"), std::invalid_argument);
}

TEST(PlantDescription, ReadsEveryKey) {
  const bb::fmi::PlantDescription d = bb::fmi::parse_plant_description(
      "# comment\nkind = urdf\ndt = 0.002\nsubsteps = 2\nurdf = arm.urdf\nactuated = a b\n"
      "param.a.q0 = 0.25  # trailing comment\nguid = {g}\n",
      "plant.txt");
  EXPECT_EQ(d.kind, "urdf");
  EXPECT_DOUBLE_EQ(*d.dt, 0.002);
  EXPECT_EQ(*d.substeps, 2);
  EXPECT_EQ(d.urdf, "arm.urdf");
  EXPECT_EQ(*d.actuated, (std::vector<std::string>{"a", "b"}));
  EXPECT_DOUBLE_EQ(d.parameters.at("a.q0"), 0.25);
  EXPECT_EQ(d.guid, "{g}");
  const bb::fmi::PlantDescription c = bb::fmi::parse_plant_description("kind = cartpole\n", "plant.txt");
  EXPECT_FALSE(c.dt.has_value());  // the plant's own default applies
}

TEST(PlantDescription, ErrorsNameTheLineAndTheKey) {
  EXPECT_EQ(error_of("kind = cartpole\nspeed = 3\n"),
            "plant.txt:2: unknown key 'speed' (keys: kind, dt, substeps, urdf, actuated, guid, param.<name>)");
  EXPECT_EQ(error_of("kind = boat\n"), "plant.txt:1: kind = 'boat': expected cartpole, furuta or urdf");
  EXPECT_EQ(error_of("kind = cartpole\ndt = -1\n"), "plant.txt:2: dt = -1: expected a period > 0 s");
  EXPECT_EQ(error_of("kind = cartpole\nsubsteps = 1.5\n"),
            "plant.txt:2: substeps = 1.5: expected a whole number in [1, 1000]");
  EXPECT_EQ(error_of("kind = cartpole\nparam.M = heavy\n"), "plant.txt:2: param.M = 'heavy' is not a number");
  EXPECT_EQ(error_of("dt = 0.001\n"), "plant.txt:1: no 'kind = cartpole | furuta | urdf' line");
  EXPECT_EQ(error_of("kind = urdf\n"), "plant.txt:1: kind = urdf needs a 'urdf = FILE' line");
  EXPECT_EQ(error_of("kind = cartpole\nurdf = a.urdf\n"),
            "plant.txt:2: 'urdf' and 'actuated' are for kind = urdf only, not cartpole");
  EXPECT_EQ(error_of("kind\n"), "plant.txt:1: 'kind' is not 'key = value'");
}
