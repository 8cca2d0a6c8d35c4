#include "bb/multibody/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bb/block_api/interrupt.hpp"
#include "bb/multibody/model_checks.hpp"
#include "bb/multibody/urdf_error.hpp"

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

std::string megabytes(std::size_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

// A regular file only, of at most kMaxUrdfBytes: a device (/dev/zero), a
// FIFO or a file that grows while read would otherwise be read until memory
// runs out. O_NONBLOCK: opening a FIFO does not wait for a writer (it is
// refused at fstat).
std::string read_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    fail(path, std::string("cannot open the URDF file (") + std::strerror(errno) + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail(path, std::string("cannot read the URDF file (") + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) fail(path, "is a directory, not a URDF file");
  if (!S_ISREG(st.st_mode)) {
    fail(path, "is not a regular file (a device, FIFO or socket): a URDF is read from a regular file only");
  }
  if (static_cast<std::size_t>(st.st_size) > kMaxUrdfBytes) {
    fail(path, "is " + std::to_string(st.st_size) + " bytes, over the " + megabytes(kMaxUrdfBytes) +
                   " a URDF may have");
  }
  std::string text;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t got = ::read(fd, chunk, sizeof chunk);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) fail(path, std::string("cannot read the URDF file (") + std::strerror(errno) + ")");
    if (got == 0) break;
    // A file that grows while it is read is held to the cap too.
    if (text.size() + static_cast<std::size_t>(got) > kMaxUrdfBytes) {
      fail(path, "grew past the " + megabytes(kMaxUrdfBytes) + " a URDF may have while it was read");
    }
    text.append(chunk, static_cast<std::size_t>(got));
  }
  return text;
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

// The caller's interrupt poll, read every kEvery elements.
struct Poll {
  static constexpr std::size_t kEvery = 4096;
  LoadInterrupted interrupted;
  void now() const {
    if (interrupted != nullptr && interrupted()) throw RunInterrupted();
  }
  void every(std::size_t i) const {
    if (i % kEvery == kEvery - 1) now();
  }
};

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

// The markup nesting of `xml` (tags opened and not yet closed), at most
// kMaxDepth. TinyXML parses and frees a document recursively, so a deeply
// nested one (a few MiB of "<a>") would overflow the stack: refused before
// it is parsed. Comments, CDATA, declarations and processing instructions
// open nothing; a malformed rest is TinyXML's to report.
void check_nesting(const std::string& source, const std::string& xml) {
  constexpr std::size_t kMaxDepth = 256;  // a URDF nests ~5 deep
  std::size_t depth = 0;
  auto skip_past = [&](std::size_t from, const char* end) {
    const std::size_t at = xml.find(end, from);
    return at == std::string::npos ? xml.size() : at + std::strlen(end);
  };
  for (std::size_t i = 0; i < xml.size(); ++i) {
    if (xml[i] != '<') continue;
    if (xml.compare(i, 4, "<!--") == 0) {
      i = skip_past(i, "-->") - 1;
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past(i, "]]>") - 1;
    } else if (i + 1 < xml.size() && (xml[i + 1] == '?' || xml[i + 1] == '!')) {
      i = skip_past(i, ">") - 1;
    } else if (i + 1 < xml.size() && xml[i + 1] == '/') {
      if (depth > 0) --depth;
    } else {
      // An opening tag; "<a/>" opens and closes. Quoted values may hold '>'.
      std::size_t j = i + 1;
      char quote = 0;
      for (; j < xml.size() && (quote != 0 || xml[j] != '>'); ++j) {
        if (quote == 0 && (xml[j] == '"' || xml[j] == '\'')) {
          quote = xml[j];
        } else if (xml[j] == quote) {
          quote = 0;
        }
      }
      if (j >= xml.size() || xml[j - 1] != '/') ++depth;
      if (depth > kMaxDepth) {
        const auto line = 1 + std::count(xml.begin(), xml.begin() + static_cast<std::ptrdiff_t>(i), '\n');
        fail(source, "malformed XML at line " + std::to_string(line) + ": elements nested over " +
                         std::to_string(kMaxDepth) + " deep");
      }
    }
  }
}

// TinyXML keeps what it does not recognise (a "<<<>>>", a "<1a>") as an
// unknown node instead of failing: malformed XML is an error here. A
// <!DOCTYPE ...> is kept as one too and allowed. Walked without recursion.
void reject_unknown_nodes(const std::string& source, const TiXmlDocument& doc) {
  const TiXmlNode* node = doc.FirstChild();
  while (node != nullptr) {
    if (node->Type() == TiXmlNode::TINYXML_UNKNOWN && node->ValueStr().rfind('!', 0) != 0) {
      fail(source, "malformed XML at line " + std::to_string(node->Row()) + ", column " +
                       std::to_string(node->Column()) + ": '<" + node->ValueStr().substr(0, 40) +
                       ">' is not an element, comment or declaration");
    }
    if (node->FirstChild() != nullptr) {
      node = node->FirstChild();
      continue;
    }
    while (node != nullptr && node->NextSibling() == nullptr) node = node->Parent();
    if (node != nullptr) node = node->NextSibling();
  }
}

DocumentFacts read_document(const std::string& source, const std::string& xml, const Poll& poll) {
  if (xml.find_first_not_of(" \t\r\n") == std::string::npos) fail(source, "the URDF is empty");
  check_nesting(source, xml);
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    // TinyXML gives no line for a document that ends inside an element.
    const std::string at = doc.ErrorRow() > 0 ? "at line " + std::to_string(doc.ErrorRow()) + ", column " +
                                                    std::to_string(doc.ErrorCol())
                                              : "(unclosed at the end of the document)";
    fail(source, "malformed XML " + at + ": " + doc.ErrorDesc());
  }
  reject_unknown_nodes(source, doc);
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot") {
    fail(source, std::string("the document's root element is <") + (robot ? robot->Value() : "") +
                     ">, not <robot>: not a URDF");
  }
  DocumentFacts facts;
  for (const TiXmlElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link")) {
    poll.every(facts.link_order.size());
    facts.link_order.push_back(attribute(e, "name"));
  }
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    poll.every(facts.joint_order.size());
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

UrdfDocument read_urdf(const std::string& path_or_xml) {
  const bool text = is_xml_text(path_or_xml);
  if (!text && path_or_xml.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw UrdfError("URDF: empty; expected a file path or URDF XML text");
  }
  if (text && path_or_xml.size() > kMaxUrdfBytes) {
    fail(kTextSource, "the text is " + std::to_string(path_or_xml.size()) + " bytes, over the " +
                          megabytes(kMaxUrdfBytes) + " a URDF may have");
  }
  if (text) return {kTextSource, path_or_xml};
  return {path_or_xml, read_file(path_or_xml)};
}

MultibodyModel load_urdf(const UrdfDocument& document, LoadInterrupted interrupted) {
  const Poll poll{interrupted};
  const std::string& source = document.source;
  const std::string& xml = document.xml;
  const DocumentFacts facts = read_document(source, xml, poll);
  poll.now();

  std::vector<std::string> messages;
  const urdf::ModelInterfaceSharedPtr parsed = parse_with_urdfdom(xml, messages);
  // urdfdom's links hold their children by shared_ptr, so a cycle of joints
  // (refused below, by validate_model) would never be freed: the links are
  // unlinked when the load ends, however it ends.
  struct Unlink {
    const urdf::ModelInterfaceSharedPtr& model;
    ~Unlink() {
      if (!model) return;
      for (auto& named : model->links_) {
        named.second->child_links.clear();
        named.second->child_joints.clear();
      }
    }
  } unlink{parsed};
  // urdfdom goes on after some errors (an <inertial> without <mass> gives
  // a massless link): any error it reported fails the load.
  if (!parsed || !messages.empty()) {
    fail(source, "not a valid URDF: " + (messages.empty() ? std::string("urdfdom gave no reason") : join(messages, "; ")));
  }
  poll.now();

  MultibodyModel model;
  model.name = parsed->getName();
  model.source = source;
  model.root = parsed->getRoot() ? parsed->getRoot()->name : "";
  for (std::size_t i = 0; i < facts.link_order.size(); ++i) {
    poll.every(i);
    model.links.push_back(to_link(*parsed->getLink(facts.link_order[i])));
  }
  for (std::size_t i = 0; i < facts.joint_order.size(); ++i) {
    poll.every(i);
    model.joints.push_back(to_joint(source, *parsed->getJoint(facts.joint_order[i]), facts.states_bounds[i]));
  }
  model.transmissions = facts.transmissions;
  poll.now();
  validate_model(model);
  return model;
}

MultibodyModel load_urdf(const std::string& path_or_xml) { return load_urdf(read_urdf(path_or_xml)); }

}  // namespace bb
