// A peer playing MOCA's drivers over eProsima Fast DDS (Debian's libfastrtps 2.9, the default
// middleware of ROS 2), an independent DDS implementation: ROS 2's type names
// (`pkg::msg::dds_::Type_`), topic mangling (`rt/...`), CDR encoded by Fast CDR. Built and run by
// tests/ros2/interop_fastdds.sh (scripts/fastdds.sh builds it).
//
// Modes (exit status 1 when a check fails):
//   link     the link test, as robot_peer.py: good and malformed messages on every input, a
//            best-effort clamp-switch writer the configuration does not accept, and every output
//            decoded and checked bit for bit against what examples/link_check publishes;
//   drivers  static drivers, each stream on its own thread and clock: joint states at 1 kHz, the FT
//            at its own rate stamped by its clock (--ft-offset-us), odometry at 50 Hz and motion
//            capture at 120 Hz with their own offsets; checks what mocaman commands: the first torque
//            and hand commands it wrote arrive (--expect-first-command), NaN wrenches from
//            --nan-at-s on stop the base (zero twist, a fault), a second wrench writer
//            (--two-writers) is offered, the controllers' subscriptions come up late
//            (--commands-after-s), the node announces its enclave (--expect-enclave); with
//            --lockstep, every stream stamped by one driver clock ticking 1 ms a publication;
//   load     a misbehaving driver: joint states at 10 kHz, one with 10^5 joints and a wrench with a
//            1 MB frame id every 100 ms.
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using eprosima::fastcdr::Cdr;
using eprosima::fastcdr::FastBuffer;
using eprosima::fastrtps::rtps::SerializedPayload_t;

// A message as its CDR bytes, encapsulation header included; encoded and decoded by Fast CDR.
struct Raw {
  std::vector<char> bytes;
};

class RawType : public TopicDataType {
 public:
  RawType(const std::string& name, uint32_t max_bytes) {
    setName(name.c_str());
    m_typeSize = max_bytes;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* p) override {
    auto* r = static_cast<Raw*>(data);
    if (r->bytes.size() > p->max_size) return false;
    std::memcpy(p->data, r->bytes.data(), r->bytes.size());
    p->length = static_cast<uint32_t>(r->bytes.size());
    p->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(SerializedPayload_t* p, void* data) override {
    auto* r = static_cast<Raw*>(data);
    r->bytes.assign(reinterpret_cast<char*>(p->data), reinterpret_cast<char*>(p->data) + p->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data]() { return static_cast<uint32_t>(static_cast<Raw*>(data)->bytes.size()); };
  }
  void* createData() override { return new Raw(); }
  void deleteData(void* data) override { delete static_cast<Raw*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

// Encoding with Fast CDR.
struct Enc {
  FastBuffer fb;
  Cdr cdr;
  Enc() : cdr(fb, Cdr::LITTLE_ENDIANNESS, Cdr::DDS_CDR) { cdr.serialize_encapsulation(); }
  Raw done() {
    Raw r;
    r.bytes.assign(fb.getBuffer(), fb.getBuffer() + cdr.getSerializedDataLength());
    return r;
  }
};

static int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

static void header(Cdr& c, int64_t stamp, const std::string& frame) {
  int32_t sec = static_cast<int32_t>(stamp / 1000000000);
  uint32_t nsec = static_cast<uint32_t>(stamp % 1000000000);
  c << sec << nsec << frame;
}

static Raw joint_state(int64_t stamp, const std::vector<std::string>& names,
                       const std::vector<double>& q, const std::vector<double>& qd,
                       const std::string& frame = "") {
  Enc e;
  header(e.cdr, stamp, frame);
  std::vector<double> effort(names.size(), 0.0);
  e.cdr << names << q << qd << effort;
  return e.done();
}

static Raw wrench(int64_t stamp, const double w[6], const std::string& frame = "ft_sensor") {
  Enc e;
  header(e.cdr, stamp, frame);
  for (int i = 0; i < 6; ++i) e.cdr << w[i];
  return e.done();
}

static Raw odometry(int64_t stamp, double x, double qw) {
  Enc e;
  header(e.cdr, stamp, "odom");
  e.cdr << std::string("base_link");
  double pose[7] = {x, 0, 0, 0, 0, 0, qw};
  for (double v : pose) e.cdr << v;
  for (int i = 0; i < 36; ++i) e.cdr << 0.0;
  for (int i = 0; i < 6; ++i) e.cdr << 0.0;
  for (int i = 0; i < 36; ++i) e.cdr << 0.0;
  return e.done();
}

static Raw pose_stamped(int64_t stamp, double x, double qw) {
  Enc e;
  header(e.cdr, stamp, "world");
  double p[7] = {x, 0, 1.0, 0, 0, 0, qw};
  for (double v : p) e.cdr << v;
  return e.done();
}

static Raw boolean(bool b) {
  Enc e;
  e.cdr << b;
  return e.done();
}

static Raw string_msg(const std::string& s) {
  Enc e;
  e.cdr << s;
  return e.done();
}

// Decoding.
struct Dec {
  FastBuffer fb;
  Cdr cdr;
  explicit Dec(Raw& r)
      : fb(r.bytes.data(), r.bytes.size()), cdr(fb, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR) {
    cdr.read_encapsulation();
  }
};

static std::vector<double> float64_multi_array(Raw& r) {
  Dec d(r);
  uint32_t ndim = 0;
  d.cdr >> ndim;
  for (uint32_t i = 0; i < ndim; ++i) {
    std::string label;
    uint32_t size = 0, stride = 0;
    d.cdr >> label >> size >> stride;
  }
  uint32_t offset = 0;
  std::vector<double> data;
  d.cdr >> offset >> data;
  return data;
}

static std::vector<double> doubles(Raw& r, int n) {
  Dec d(r);
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) d.cdr >> v[i];
  return v;
}

static std::string string_of(Raw& r) {
  Dec d(r);
  std::string s;
  d.cdr >> s;
  return s;
}

// The participants discovered: name and USER_DATA (ROS 2 announces `enclave=/;` there), as Fast
// DDS decodes them.
struct Participants : public DomainParticipantListener {
  std::mutex m;
  std::vector<std::pair<std::string, std::string>> seen;
  void on_participant_discovery(DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT)
      return;
    const auto& u = info.info.m_userData.data_vec();
    std::lock_guard<std::mutex> g(m);
    seen.emplace_back(info.info.m_participantName.to_string(), std::string(u.begin(), u.end()));
  }
  // Whether a participant named `name` announced `user_data`; prints every one seen.
  bool announced(const std::string& name, const std::string& user_data) {
    std::lock_guard<std::mutex> g(m);
    bool found = false;
    for (auto& [n, u] : seen) {
      std::printf("participant discovered: name `%s`, user data `%s`\n", n.c_str(), u.c_str());
      found = found || (n == name && u == user_data);
    }
    return found;
  }
};

// The endpoints of one participant.
struct Dds {
  DomainParticipant* dp = nullptr;
  Publisher* pub = nullptr;
  Subscriber* sub = nullptr;
  std::map<std::string, Topic*> topics;
  Participants participants;

  explicit Dds(uint32_t max_bytes = 1 << 16) : max_bytes_(max_bytes) {
    DomainParticipantQos q = PARTICIPANT_QOS_DEFAULT;
    q.name("mocaman_fastdds_peer");
    dp = DomainParticipantFactory::get_instance()->create_participant(0, q, &participants);
    if (!dp) throw std::runtime_error("no participant");
    pub = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    sub = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  }
  Topic* topic(const std::string& name, const std::string& type) {
    auto it = topics.find(name);
    if (it != topics.end()) return it->second;
    TypeSupport ts(new RawType(type, max_bytes_));
    ts.register_type(dp);
    Topic* t = dp->create_topic("rt" + name, type, TOPIC_QOS_DEFAULT);
    topics[name] = t;
    return t;
  }
  DataWriter* writer(const std::string& name, const std::string& type, bool reliable, int depth,
                     bool async = false) {
    DataWriterQos q = DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    if (async) q.publish_mode().kind = ASYNCHRONOUS_PUBLISH_MODE;
    return pub->create_datawriter(topic(name, type), q);
  }
  DataReader* reader(const std::string& name, const std::string& type) {
    DataReaderQos q = DATAREADER_QOS_DEFAULT;
    q.reliability().kind = RELIABLE_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = 100;
    return sub->create_datareader(topic(name, type), q);
  }
  ~Dds() {
    dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(dp);
  }

 private:
  uint32_t max_bytes_;
};

static const char* JS = "sensor_msgs::msg::dds_::JointState_";
static const char* ODOM = "nav_msgs::msg::dds_::Odometry_";
static const char* WRENCH = "geometry_msgs::msg::dds_::WrenchStamped_";
static const char* BOOL = "std_msgs::msg::dds_::Bool_";
static const char* STRING = "std_msgs::msg::dds_::String_";
static const char* POSE = "geometry_msgs::msg::dds_::PoseStamped_";
static const char* F64ARRAY = "std_msgs::msg::dds_::Float64MultiArray_";
static const char* TWIST = "geometry_msgs::msg::dds_::Twist_";
static const char* F64 = "std_msgs::msg::dds_::Float64_";

struct Args {
  std::vector<std::string> a;
  bool has(const std::string& k) const {
    for (auto& x : a)
      if (x == k) return true;
    return false;
  }
  double num(const std::string& k, double d) const {
    for (size_t i = 0; i + 1 < a.size(); ++i)
      if (a[i] == k) return std::stod(a[i + 1]);
    return d;
  }
};

static std::vector<std::string> arm_names() {
  std::vector<std::string> n;
  for (int i = 1; i <= 7; ++i) n.push_back("panda_joint" + std::to_string(i));
  return n;
}

// What arrives on the command topics.
struct Commands {
  DataReader *tau, *twist, *hand, *status;
  long n_tau = 0, n_twist = 0, n_hand = 0, n_status = 0;
  int64_t first_tau_seq = -1, first_hand_seq = -1;
  std::vector<double> last_twist{0, 0, 0, 0, 0, 0};
  std::string last_status;
  std::vector<std::string> bad;
  std::function<void(const std::vector<double>&)> on_tau;
  std::function<void(const std::vector<double>&)> on_twist;

  explicit Commands(Dds& d)
      : tau(d.reader("/effort_controller/commands", F64ARRAY)),
        twist(d.reader("/robot/robotnik_base_control/cmd_vel", TWIST)),
        hand(d.reader("/softhand/closure", F64)),
        status(d.reader("/mocaman/status", STRING)) {}

  void drain() {
    Raw r;
    SampleInfo info;
    while (tau->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (first_tau_seq < 0) first_tau_seq = info.sample_identity.sequence_number().to64long();
      ++n_tau;
      auto v = float64_multi_array(r);
      if (v.size() != 7) bad.push_back("torque of " + std::to_string(v.size()) + " values");
      for (double x : v)
        if (!std::isfinite(x)) bad.push_back("non-finite torque");
      if (on_tau) on_tau(v);
    }
    while (twist->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++n_twist;
      last_twist = doubles(r, 6);
      if (on_twist) on_twist(last_twist);
    }
    while (hand->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (first_hand_seq < 0) first_hand_seq = info.sample_identity.sequence_number().to64long();
      ++n_hand;
    }
    while (status->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++n_status;
      last_status = string_of(r);
      if (last_status.rfind("mode=", 0) != 0) bad.push_back("status `" + last_status + "`");
      // mocaman's status names a fault (`fault=FtStale`) exactly when its mode is one.
      bool faulted = last_status.find("mode=Fault(") != std::string::npos;
      bool named = last_status.find(" fault=") != std::string::npos &&
                   last_status.find(" fault=-") == std::string::npos;
      if (last_status.find(" fault=") != std::string::npos && faulted != named)
        bad.push_back("status `" + last_status + "`: mode and fault disagree");
    }
  }
};

// The link test: robot_peer.py's sequence, over Fast DDS.
static int run_link(const Args& args) {
  double seconds = args.num("--seconds", 7.0);
  Dds d;
  auto* w_js = d.writer("/franka/joint_states", JS, false, 5);
  auto* w_odom = d.writer("/robot/robotnik_base_control/odom", ODOM, false, 5);
  auto* w_ft = d.writer("/ft_sensor/wrench", WRENCH, false, 5);
  auto* w_clamp = d.writer("/moca/clamp_switch", BOOL, true, 10);
  auto* w_gest = d.writer("/myo/gesture", STRING, true, 10);
  auto* w_pose = d.writer("/optitrack/wrist/pose", POSE, false, 5);
  // A second switch driver, best effort where the link subscribes reliably: nothing matches, and
  // the link must report it.
  Dds d_be;
  auto* w_clamp_be = d_be.writer("/moca/clamp_switch", BOOL, false, 5);
  Commands cmd(d);
  // link_check publishes torque (v, -v, v, ...) with v = k * 1e-3, twist (0.1, 0, 0; 0, 0, 0.05),
  // hand 0.5: every value must arrive bit for bit.
  cmd.on_tau = [&](const std::vector<double>& v) {
    if (v.size() != 7) return;
    double k = std::round(v[0] / 1e-3);
    for (int i = 0; i < 7; ++i) {
      double want = (i % 2 == 0 ? 1.0 : -1.0) * (k * 1e-3);
      if (std::memcmp(&want, &v[i], sizeof(double)) != 0)
        cmd.bad.push_back("torque[" + std::to_string(i) + "] not bit-identical");
    }
  };
  cmd.on_twist = [&](const std::vector<double>& v) {
    const double want[6] = {0.1, 0.0, 0.0, 0.0, 0.0, 0.05};
    if (std::memcmp(want, v.data(), sizeof(want)) != 0) cmd.bad.push_back("twist not bit-identical");
  };
  auto names = arm_names();
  auto t0 = std::chrono::steady_clock::now();
  long k = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    ++k;
    int64_t now = now_ns();
    auto n8 = names;
    n8.push_back("panda_finger_joint1");
    std::vector<double> q8, z8(8, 0.0);
    for (int i = 0; i < 8; ++i) q8.push_back(0.1 * i);
    Raw js = joint_state(now, n8, q8, z8);
    Raw odom = odometry(now, 0.01 * k, 1.0);
    double w[6] = {0, 0, -4.6, 0, 0, 0};
    Raw ft = wrench(now, w);
    Raw pose = pose_stamped(now, 0.6, 1.0);
    long phase = k % 50;
    bool late = k > 100;
    if (late && phase == 10) {
      js = joint_state(now, names, std::vector<double>(7, 0.0), std::vector<double>(6, 0.0));
    } else if (late && phase == 20) {
      auto bad = names;
      bad[6] = "panda_joint9";
      js = joint_state(now, bad, std::vector<double>(7, 0.0), std::vector<double>(7, 0.0));
    } else if (late && phase == 30) {
      q8[2] = NAN;
      js = joint_state(now, n8, q8, z8);
      double wn[6] = {0, 0, -4.6, INFINITY, 0, 0};
      ft = wrench(now, wn);
    } else if (late && phase == 40) {
      js = joint_state(now - 50000000, n8, q8, z8);  // older than the last: out of order
      odom = odometry(now + 500000000, 0.01 * k, 1.0);  // from the future
      pose = pose_stamped(now, 0.6, 2.0);  // not a unit quaternion
    } else if (late && phase == 45) {
      js = joint_state(now - 20000000, n8, q8, z8);  // stale (after a 40 ms pause)
    }
    if (!(late && phase >= 41 && phase <= 44)) w_js->write(&js);
    w_odom->write(&odom);
    w_ft->write(&ft);
    w_pose->write(&pose);
    if (k % 20 == 0) {
      Raw on = boolean(true), off = boolean(false);
      w_clamp->write(&on);
      w_clamp_be->write(&off);
    }
    if (late && k % 60 == 0) {
      for (const char* g : {"3", "fist", "thumbs_up"}) {
        Raw s = string_msg(g);
        w_gest->write(&s);
      }
    }
    cmd.drain();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::printf("robot peer (Fast DDS): received torque %ld, twist %ld, hand %ld, status %ld\n",
              cmd.n_tau, cmd.n_twist, cmd.n_hand, cmd.n_status);
  if (!cmd.bad.empty() || cmd.n_tau < 50 || cmd.n_twist < 50 || cmd.n_hand < 50 ||
      cmd.n_status < 50) {
    std::fprintf(stderr, "FAILED: %zu bad outputs (first: %s)\n", cmd.bad.size(),
                 cmd.bad.empty() ? "-" : cmd.bad[0].c_str());
    return 1;
  }
  return 0;
}

// A thread publishing `make(stamp)` every `period_ns` of its own clock (the wall clock plus
// `offset_ns`), until `stop`.
static std::thread stream(std::atomic<bool>& stop, int64_t period_ns, int64_t offset_ns,
                          std::function<void(int64_t)> publish) {
  return std::thread([&stop, period_ns, offset_ns, publish]() {
    auto next = std::chrono::steady_clock::now();
    while (!stop.load()) {
      publish(now_ns() + offset_ns);
      next += std::chrono::nanoseconds(period_ns);
      std::this_thread::sleep_until(next);
    }
  });
}

static int run_drivers(const Args& args) {
  double seconds = args.num("--seconds", 30.0);
  int64_t ft_offset = static_cast<int64_t>(args.num("--ft-offset-us", 0) * 1000);
  int64_t ft_period = static_cast<int64_t>(1e9 / args.num("--ft-rate-hz", 1000));
  double nan_at = args.num("--nan-at-s", -1);
  Dds d;
  std::mutex m;  // one DDS call at a time per writer is enough; a lock keeps it simple
  auto* w_js = d.writer("/franka/joint_states", JS, false, 5);
  auto* w_odom = d.writer("/robot/robotnik_base_control/odom", ODOM, false, 5);
  auto* w_ft = d.writer("/ft_sensor/wrench", WRENCH, false, 5);
  auto* w_clamp = d.writer("/moca/clamp_switch", BOOL, true, 10);
  auto* w_pose = d.writer("/optitrack/wrist/pose", POSE, false, 5);
  std::unique_ptr<Dds> d2;
  DataWriter* w_ft2 = nullptr;
  if (args.has("--two-writers")) {
    d2 = std::make_unique<Dds>();
    w_ft2 = d2->writer("/ft_sensor/wrench", WRENCH, false, 5);
  }
  // The controllers that take the commands: in the drivers' participant from the start, or
  // (--commands-after-s S) in a participant of their own that comes up S s later, as
  // ros2_control's spawner loads the effort controller after the joint state broadcaster.
  double commands_after = args.num("--commands-after-s", 0);
  std::unique_ptr<Dds> d_cmd;
  std::unique_ptr<Commands> cmdp;
  if (commands_after <= 0) cmdp = std::make_unique<Commands>(d);
  auto names = arm_names();
  std::vector<double> q = {0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8}, z(7, 0.0);
  std::atomic<bool> stop{false};
  auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto publish_ft = [&](int64_t t) {
    double w[6] = {0, 0, -4.6, 0, 0, 0};
    if (nan_at >= 0 && elapsed() > nan_at) w[0] = NAN;
    Raw r = wrench(t, w);
    w_ft->write(&r);
    if (w_ft2) {
      Raw r2 = wrench(t, w);
      w_ft2->write(&r2);
    }
  };
  auto publish_odometry = [&](int64_t t) {
    Raw r = odometry(t, 0.0, 1.0);
    w_odom->write(&r);
    Raw b = boolean(false);
    w_clamp->write(&b);
  };
  auto publish_pose = [&](int64_t t) {
    Raw r = pose_stamped(t, 0.6, 1.0);
    w_pose->write(&r);
  };
  auto publish_joints = [&](int64_t t) {
    Raw r = joint_state(t, names, q, z);
    w_js->write(&r);
  };
  std::vector<std::thread> th;
  if (args.has("--lockstep")) {
    // One clock for every driver, as a robot controller that samples its sensors with its
    // joints: tick k at T0 + k ms of that clock (not the wall clock: a stall of this thread or of
    // the machine delays the ticks, never the stamps against one another). Each tick the FT
    // (stamped T + --ft-offset-us) first, odometry every 20 ticks (T - 0.3 ms), the wrist every
    // 8 ticks (T + 0.2 ms), then the joint state (T), which under trigger JointStates is the
    // cycle's time.
    th.push_back(std::thread([&]() {
      const int64_t t0_ns = now_ns();
      auto next = std::chrono::steady_clock::now();
      for (int64_t k = 0; !stop.load(); ++k) {
        int64_t t = t0_ns + k * 1000000;
        publish_ft(t + ft_offset);
        if (k % 20 == 0) publish_odometry(t - 300000);
        if (k % 8 == 0) publish_pose(t + 200000);
        publish_joints(t);
        next += std::chrono::milliseconds(1);
        // Behind by more than 2 ticks (this thread or the machine stalled): go on from now, one
        // tick at a time, as a driver samples at its rate; a burst of the missed ticks would
        // bring joint states newer than the FT a poll has just taken.
        auto now = std::chrono::steady_clock::now();
        if (next + std::chrono::milliseconds(2) < now) next = now;
        std::this_thread::sleep_until(next);
      }
    }));
  } else {
    th.push_back(stream(stop, 1000000, 0, publish_joints));
    th.push_back(stream(stop, ft_period, ft_offset, publish_ft));
    th.push_back(stream(stop, 20000000, -300000, publish_odometry));
    th.push_back(stream(stop, 8333333, 200000, publish_pose));
  }
  std::string stop_file = "";
  for (size_t i = 0; i + 1 < args.a.size(); ++i)
    if (args.a[i] == "--until-file") stop_file = args.a[i + 1];
  bool nan_stopped = false;
  while (elapsed() < seconds) {
    if (!cmdp && elapsed() >= commands_after) {
      d_cmd = std::make_unique<Dds>();
      cmdp = std::make_unique<Commands>(*d_cmd);
    }
    if (!cmdp) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    Commands& cmd = *cmdp;
    cmd.drain();
    if (nan_at >= 0 && elapsed() > nan_at + 0.5) {
      bool zero = true;
      for (double v : cmd.last_twist) zero = zero && v == 0.0;
      // The link refuses the NaN samples (NonFinite): the stream ages and the supervisor faults.
      nan_stopped = zero && cmd.last_status.find("mode=Fault(") != std::string::npos;
    }
    if (!stop_file.empty()) {
      FILE* f = std::fopen(stop_file.c_str(), "r");
      if (f) {
        std::fclose(f);
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  stop = true;
  for (auto& t : th) t.join();
  if (!cmdp) {
    std::fprintf(stderr, "FAILED: the controllers never came up\n");
    return 1;
  }
  Commands& cmd = *cmdp;
  cmd.drain();
  std::printf(
      "drivers (Fast DDS): received torque %ld (first sequence number %lld), twist %ld, hand %ld "
      "(first %lld), status %ld; last status `%s`\n",
      cmd.n_tau, static_cast<long long>(cmd.first_tau_seq), cmd.n_twist, cmd.n_hand,
      static_cast<long long>(cmd.first_hand_seq), cmd.n_status, cmd.last_status.c_str());
  int rc = 0;
  if (!cmd.bad.empty()) {
    std::fprintf(stderr, "FAILED: %s\n", cmd.bad[0].c_str());
    rc = 1;
  }
  if (cmd.n_tau < 1) {
    std::fprintf(stderr, "FAILED: no torque command received\n");
    rc = 1;
  }
  if (args.has("--expect-first-command") && (cmd.first_tau_seq != 1 || cmd.first_hand_seq != 1)) {
    std::fprintf(stderr,
                 "FAILED: the first commands did not arrive (first torque %lld, hand %lld)\n",
                 static_cast<long long>(cmd.first_tau_seq),
                 static_cast<long long>(cmd.first_hand_seq));
    rc = 1;
  }
  // The node's enclave, announced as ROS 2 participants do (--expect-enclave /).
  std::string enclave;
  for (size_t i = 0; i + 1 < args.a.size(); ++i)
    if (args.a[i] == "--expect-enclave") enclave = args.a[i + 1];
  if (!d.participants.announced(enclave, "enclave=" + enclave + ";") && !enclave.empty()) {
    std::fprintf(stderr, "FAILED: no participant named `%s` announced `enclave=%s;`\n",
                 enclave.c_str(), enclave.c_str());
    rc = 1;
  }
  if (nan_at >= 0 && !nan_stopped) {
    std::fprintf(stderr, "FAILED: a NaN wrench did not stop the base (last status `%s`)\n",
                 cmd.last_status.c_str());
    rc = 1;
  }
  return rc;
}

static int run_load(const Args& args) {
  double seconds = args.num("--seconds", 5.0);
  Dds d(8u << 20);
  auto* w_js = d.writer("/franka/joint_states", JS, false, 5, true);
  auto* w_ft = d.writer("/ft_sensor/wrench", WRENCH, false, 5, true);
  auto* w_odom = d.writer("/robot/robotnik_base_control/odom", ODOM, false, 5);
  auto names = arm_names();
  std::vector<double> q(7, 0.1), z(7, 0.0);
  std::vector<std::string> big_names;
  for (int i = 0; i < 100000; ++i) big_names.push_back("joint_" + std::to_string(i));
  std::vector<double> big_q(100000, 0.0);
  std::string big_frame(1 << 20, 'f');
  long sent = 0, big = 0, frames = 0;
  auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  long k = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    int64_t t = now_ns();
    Raw r = joint_state(t, names, q, z);
    w_js->write(&r);
    ++sent;
    ++k;
    if (k % 10 == 0) {
      double w[6] = {0, 0, -4.6, 0, 0, 0};
      Raw f = wrench(t, w);
      w_ft->write(&f);
    }
    if (k % 200 == 0) {
      Raw o = odometry(t, 0.0, 1.0);
      w_odom->write(&o);
    }
    if (k % 1000 == 0) {
      Raw b = joint_state(t, big_names, big_q, big_q);
      w_js->write(&b);
      ++big;
      double w[6] = {0, 0, -4.6, 0, 0, 0};
      Raw f = wrench(t, w, big_frame);
      w_ft->write(&f);
      ++frames;
    }
    next += std::chrono::microseconds(100);  // 10 kHz
    std::this_thread::sleep_until(next);
  }
  std::printf(
      "misbehaving driver (Fast DDS): %ld joint states at 10 kHz, %ld with 10^5 joints, %ld "
      "wrenches with a 1 MB frame id\n",
      sent, big, frames);
  return 0;
}

int main(int argc, char** argv) {
  Args args;
  for (int i = 1; i < argc; ++i) args.a.push_back(argv[i]);
  std::string mode = argc > 1 ? argv[1] : "";
  try {
    if (mode == "link") return run_link(args);
    if (mode == "drivers") return run_drivers(args);
    if (mode == "load") return run_load(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "FAILED: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: fastdds_peer link|drivers|load [options]\n");
  return 2;
}
