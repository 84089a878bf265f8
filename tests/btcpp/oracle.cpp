// The BehaviorTree.CPP side of tests/btcpp/crosscheck.py: loads a tree exported by
// `mocaman export --to btcpp`, stands a scripted leaf in for each of our leaf IDs, ticks the
// tree once per step (Tree::tickExactlyOnce) until the root completes or `ticks` have passed,
// and prints what happened, one line per event:
//   leaf NAME STATUS   a leaf returned STATUS (its onStart / onRunning, or a condition's tick)
//   halt NAME          a running leaf was halted
//   root K STATUS      the root's status after tick K
//   error MESSAGE      BT.CPP refused the file (it does not load)
//
// Usage: oracle TREE.xml MODEL.txt SCRIPT.txt TICKS
//   MODEL.txt: one line per leaf ID: `Action|Condition ID PORT...` (the file's TreeNodesModel)
//   SCRIPT.txt: `leaf NAME S,S,...` lines and an optional `default S,...` line (S: R, S or F);
//   a leaf not listed uses its own `statuses` port (MocamanScript), else the default.
// Each leaf returns its statuses one per call, then repeats the last: the rule of
// `mocaman tick` and of the py_trees cross-check.
#include "behaviortree_cpp/bt_factory.h"

#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace BT;

static std::map<std::string, std::vector<NodeStatus>> SCRIPTS;
static std::vector<NodeStatus> DEFAULT_STATUSES;

static NodeStatus parse_status(const std::string& s)
{
  if(s == "R" || s == "RUNNING" || s == "Running")
    return NodeStatus::RUNNING;
  if(s == "S" || s == "SUCCESS" || s == "Success")
    return NodeStatus::SUCCESS;
  return NodeStatus::FAILURE;
}

static std::vector<NodeStatus> parse_list(const std::string& text, char sep)
{
  std::vector<NodeStatus> out;
  std::stringstream ss(text);
  std::string item;
  while(std::getline(ss, item, sep))
  {
    if(!item.empty())
      out.push_back(parse_status(item));
  }
  return out;
}

// The leaf's name in mocaman: an unnamed leaf is called by its type (our `Script`, exported as
// `MocamanScript` where it clashes with a BT.CPP built-in).
static std::string leaf_name(const std::string& name)
{
  const std::string prefix = "Mocaman";
  if(name.rfind(prefix, 0) == 0)
    return name.substr(prefix.size());
  return name;
}

class Scripted
{
public:
  Scripted(const std::string& name, TreeNode* node) : name_(leaf_name(name)), node_(node) {}

  NodeStatus next()
  {
    if(statuses_.empty())
    {
      auto it = SCRIPTS.find(name_);
      if(it != SCRIPTS.end())
        statuses_ = it->second;
      else if(auto own = node_->getInput<std::string>("statuses"))
        statuses_ = parse_list(own.value(), ';');
      else
        statuses_ = DEFAULT_STATUSES;
      if(statuses_.empty())
        statuses_.push_back(NodeStatus::SUCCESS);
    }
    NodeStatus s = statuses_[std::min(cursor_, statuses_.size() - 1)];
    cursor_++;
    std::cout << "leaf " << name_ << " " << toStr(s) << "\n";
    return s;
  }
  void halted() { std::cout << "halt " << name_ << "\n"; }

private:
  std::string name_;
  TreeNode* node_;
  std::vector<NodeStatus> statuses_;
  size_t cursor_ = 0;
};

class ScriptedAction : public StatefulActionNode
{
public:
  ScriptedAction(const std::string& name, const NodeConfig& cfg)
    : StatefulActionNode(name, cfg), s_(name, this)
  {}
  NodeStatus onStart() override { return s_.next(); }
  NodeStatus onRunning() override { return s_.next(); }
  void onHalted() override { s_.halted(); }

private:
  Scripted s_;
};

class ScriptedCondition : public ConditionNode
{
public:
  ScriptedCondition(const std::string& name, const NodeConfig& cfg)
    : ConditionNode(name, cfg), s_(name, this)
  {}
  NodeStatus tick() override { return s_.next(); }

private:
  Scripted s_;
};

int main(int argc, char** argv)
{
  if(argc != 5)
  {
    std::cerr << "usage: oracle TREE.xml MODEL.txt SCRIPT.txt TICKS\n";
    return 2;
  }
  BehaviorTreeFactory factory;
  std::ifstream model(argv[2]);
  std::string line;
  while(std::getline(model, line))
  {
    std::stringstream ss(line);
    std::string kind, id, port;
    ss >> kind >> id;
    if(id.empty())
      continue;
    TreeNodeManifest m;
    m.type = kind == "Condition" ? NodeType::CONDITION : NodeType::ACTION;
    m.registration_ID = id;
    while(ss >> port)
      m.ports.insert(InputPort<std::string>(port));
    if(kind == "Condition")
      factory.registerBuilder(m, [](const std::string& name, const NodeConfig& cfg) {
        return std::make_unique<ScriptedCondition>(name, cfg);
      });
    else
      factory.registerBuilder(m, [](const std::string& name, const NodeConfig& cfg) {
        return std::make_unique<ScriptedAction>(name, cfg);
      });
  }
  std::ifstream script(argv[3]);
  while(std::getline(script, line))
  {
    std::stringstream ss(line);
    std::string kind, name, list;
    ss >> kind;
    if(kind == "leaf")
    {
      ss >> name >> list;
      SCRIPTS[name] = parse_list(list, ',');
    }
    else if(kind == "default")
    {
      ss >> list;
      DEFAULT_STATUSES = parse_list(list, ',');
    }
  }
  const int ticks = std::stoi(argv[4]);
  try
  {
    std::ifstream in(argv[1]);
    std::stringstream xml;
    xml << in.rdbuf();
    auto tree = factory.createTreeFromText(xml.str());
    for(int k = 1; k <= ticks; k++)
    {
      NodeStatus s = tree.tickExactlyOnce();
      std::cout << "root " << k << " " << toStr(s) << std::endl;
      if(s != NodeStatus::RUNNING)
        break;
    }
  }
  catch(const std::exception& e)
  {
    std::string msg = e.what();
    for(auto& c : msg)
      if(c == '\n')
        c = ' ';
    std::cout << "error " << msg << std::endl;
    return 1;
  }
  return 0;
}
