#include "bb/multibody/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bb/errors.hpp"
#include "bb/multibody/model_checks.hpp"

namespace bb {

namespace {

constexpr const char* kTextSource = "<URDF text>";
constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void fail(const std::string& source, const std::string& what) { throw UrdfError(source + ": " + what); }

bool is_xml_text(const std::string& s) {
  for (char c : s) {
    if (std::isspace(static_cast<unsigned char>(c)) == 0) return c == '<';
  }
  return false;
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(path, "is a directory, not a URDF file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the URDF file (no such file, or not readable)");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) fail(path, "cannot read the URDF file");
  return text.str();
}

// urdfdom reports why it failed through console_bridge, which prints to the
// terminal by default; the messages are collected for the UrdfError instead.
// console_bridge's handler is process-wide, hence the lock.
class CollectMessages : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::mutex console_bridge_mutex;

urdf::ModelInterfaceSharedPtr parse_with_urdfdom(const std::string& xml, std::vector<std::string>& messages) {
  const std::lock_guard<std::mutex> lock(console_bridge_mutex);
  CollectMessages collect;
  const console_bridge::LogLevel level = console_bridge::getLogLevel();
  console_bridge::useOutputHandler(&collect);
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    collect.messages.push_back(e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  console_bridge::setLogLevel(level);
  messages = std::move(collect.messages);
  return model;
}

std::string attribute(const TiXmlElement* e, const char* name) {
  const char* value = e->Attribute(name);
  return value != nullptr ? value : "";
}

// What urdfdom cannot tell well or at all, read from the document itself:
// the document order of links and joints, the transmissions, and the joint
// problems urdfdom reports only as "joint xml is not initialized correctly".
struct DocumentFacts {
  std::vector<std::string> link_order;
  std::vector<std::string> joint_order;
  std::vector<std::string> transmissions;
  // Per joint (document order): whether its <limit> states lower / upper.
  // URDF's default for a missing one is 0, which would lock a joint whose
  // file states only effort and velocity; a missing bound is no bound
  // instead, as Drake reads it.
  std::vector<std::pair<bool, bool>> states_bounds;
};

DocumentFacts read_document(const std::string& source, const std::string& xml) {
  if (xml.find_first_not_of(" \t\r\n") == std::string::npos) fail(source, "the URDF is empty");
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    // TinyXML gives no line for a document that ends inside an element.
    const std::string at = doc.ErrorRow() > 0 ? "at line " + std::to_string(doc.ErrorRow()) + ", column " +
                                                    std::to_string(doc.ErrorCol())
                                              : "(unclosed at the end of the document)";
    fail(source, "malformed XML " + at + ": " + doc.ErrorDesc());
  }
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot") {
    fail(source, std::string("the document's root element is <") + (robot ? robot->Value() : "") +
                     ">, not <robot>: not a URDF");
  }
  DocumentFacts facts;
  for (const TiXmlElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link")) {
    facts.link_order.push_back(attribute(e, "name"));
  }
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    const std::string name = attribute(e, "name");
    const std::string type = attribute(e, "type");
    const std::string where = "joint '" + name + "' (line " + std::to_string(e->Row()) + ")";
    if (type == "planar" || type == "floating") {
      fail(source, where + ": type '" + type +
                       "' is not supported (supported: revolute, continuous, prismatic, fixed)");
    }
    if (e->FirstChildElement("mimic") != nullptr) {
      fail(source, where + ": mimic joints are not supported (the joint would need a coupling constraint)");
    }
    if ((type == "revolute" || type == "prismatic") && e->FirstChildElement("limit") == nullptr) {
      fail(source, where + ": a " + type +
                       " joint needs a <limit effort=... velocity=...> element (URDF requires it; lower and upper "
                       "are optional; for an unlimited revolute joint use type=\"continuous\")");
    }
    facts.joint_order.push_back(name);
    const TiXmlElement* limit = e->FirstChildElement("limit");
    facts.states_bounds.emplace_back(limit != nullptr && limit->Attribute("lower") != nullptr,
                                     limit != nullptr && limit->Attribute("upper") != nullptr);
  }
  for (const TiXmlElement* t = robot->FirstChildElement("transmission"); t;
       t = t->NextSiblingElement("transmission")) {
    for (const TiXmlElement* j = t->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      facts.transmissions.push_back(attribute(j, "name"));
    }
  }
  return facts;
}

Pose to_pose(const urdf::Pose& p) {
  Pose out;
  out.xyz = {p.position.x, p.position.y, p.position.z};
  out.quat = {p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z};
  return out;
}

JointType to_joint_type(const std::string& source, const urdf::Joint& j) {
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
      return JointType::Revolute;
    case urdf::Joint::CONTINUOUS:
      return JointType::Continuous;
    case urdf::Joint::PRISMATIC:
      return JointType::Prismatic;
    case urdf::Joint::FIXED:
      return JointType::Fixed;
    default:
      fail(source, "joint '" + j.name + "': unsupported type (supported: revolute, continuous, prismatic, fixed)");
  }
}

JointSpec to_joint(const std::string& source, const urdf::Joint& j, std::pair<bool, bool> states_bounds) {
  JointSpec spec;
  spec.name = j.name;
  spec.type = to_joint_type(source, j);
  spec.parent = j.parent_link_name;
  spec.child = j.child_link_name;
  spec.origin = to_pose(j.parent_to_joint_origin_transform);
  spec.axis = {j.axis.x, j.axis.y, j.axis.z};
  if (j.dynamics) {
    spec.damping = j.dynamics->damping;
    spec.friction = j.dynamics->friction;
  }
  if (j.limits && spec.type != JointType::Fixed) {
    // URDF requires effort; many files write 0 for "not stated": no clamp.
    spec.effort = j.limits->effort == 0.0 ? kInf : j.limits->effort;
    if (spec.type != JointType::Continuous) {
      if (states_bounds.first) spec.lower = j.limits->lower;
      if (states_bounds.second) spec.upper = j.limits->upper;
    }
  }
  return spec;
}

LinkSpec to_link(const urdf::Link& l) {
  LinkSpec spec;
  spec.name = l.name;
  if (l.inertial) {
    Inertial in;
    in.mass = l.inertial->mass;
    in.origin = to_pose(l.inertial->origin);
    in.ixx = l.inertial->ixx;
    in.ixy = l.inertial->ixy;
    in.ixz = l.inertial->ixz;
    in.iyy = l.inertial->iyy;
    in.iyz = l.inertial->iyz;
    in.izz = l.inertial->izz;
    spec.inertial = in;
  }
  return spec;
}

std::string join(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

}  // namespace

MultibodyModel load_urdf(const std::string& path_or_xml) {
  const bool text = is_xml_text(path_or_xml);
  const std::string source = text ? kTextSource : path_or_xml;
  if (!text && path_or_xml.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw UrdfError("URDF: empty; expected a file path or URDF XML text");
  }
  const std::string xml = text ? path_or_xml : read_file(path_or_xml);
  const DocumentFacts facts = read_document(source, xml);

  std::vector<std::string> messages;
  const urdf::ModelInterfaceSharedPtr parsed = parse_with_urdfdom(xml, messages);
  // urdfdom goes on after some errors (an <inertial> without <mass> gives
  // a massless link): any error it reported fails the load.
  if (!parsed || !messages.empty()) {
    fail(source, "not a valid URDF: " + (messages.empty() ? std::string("urdfdom gave no reason") : join(messages, "; ")));
  }

  MultibodyModel model;
  model.name = parsed->getName();
  model.source = source;
  model.root = parsed->getRoot() ? parsed->getRoot()->name : "";
  for (const std::string& name : facts.link_order) model.links.push_back(to_link(*parsed->getLink(name)));
  for (std::size_t i = 0; i < facts.joint_order.size(); ++i) {
    model.joints.push_back(to_joint(source, *parsed->getJoint(facts.joint_order[i]), facts.states_bounds[i]));
  }
  model.transmissions = facts.transmissions;
  validate_model(model);
  return model;
}

}  // namespace bb
