// Worst-case cycle counts of the firmware's interrupt paths, read from `avr-objdump -d`.
//
// For each function it builds the control-flow graph of the disassembly and takes the longest
// path (the code has no loops on these paths; a loop is reported as an error, since its cycles
// could not be bounded). Cycle costs are those of the ATmega168 core (AVR instruction set manual,
// "AVRe+" column). The timing model around the code (interrupt response, ADC conversion) is in
// budget() below and in README.md.
//
// Usage: seashell_avr_cycles <disassembly.lst> <report.txt> <cycles.h>
// Exits non-zero when the budget does not fit, so the build fails.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pretouch/seashell/wire_protocol.h"

namespace {

std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", v);
  return b;
}

struct Insn {
  unsigned addr = 0;
  unsigned words = 1;
  std::string op;                  // mnemonic
  std::string args;                // operands, without the comment
  std::optional<unsigned> target;  // branch/jump/call target
};

using Function = std::map<unsigned, Insn>;

std::map<std::string, Function> parse(std::istream& in) {
  std::map<std::string, Function> fns;
  const std::regex header(R"(^([0-9a-f]+) <([^>]+)>:\s*$)");
  const std::regex line(
      R"(^\s*([0-9a-f]+):\t([0-9a-f ]+)\t([a-z]+)\s*([^;]*)(;\s*(0x([0-9a-f]+))?.*)?$)");
  std::string text;
  Function* cur = nullptr;
  std::smatch m;
  while (std::getline(in, text)) {
    if (std::regex_match(text, m, header)) {
      cur = &fns[m[2]];
      continue;
    }
    if (!cur || !std::regex_match(text, m, line)) continue;
    Insn i;
    i.addr = std::stoul(m[1], nullptr, 16);
    std::string bytes = m[2];
    bytes.erase(std::remove(bytes.begin(), bytes.end(), ' '), bytes.end());
    i.words = static_cast<unsigned>(bytes.size() / 4);
    i.op = m[3];
    i.args = m[4];
    while (!i.args.empty() && (i.args.back() == ' ' || i.args.back() == '\t')) i.args.pop_back();
    const bool jumps = i.op[0] == 'b' && i.op != "bst" && i.op != "bld";
    if (jumps || i.op == "rjmp" || i.op == "jmp" || i.op == "rcall" || i.op == "call") {
      if (m[7].matched) {
        i.target = std::stoul(m[7], nullptr, 16);
      } else if (i.op == "jmp" || i.op == "call") {
        i.target = std::stoul(i.args, nullptr, 16);
      } else {
        throw std::runtime_error("branch without a resolved target at 0x" + hex(i.addr));
      }
    }
    (*cur)[i.addr] = i;
  }
  return fns;
}

bool isSkip(const std::string& op) {
  return op == "cpse" || op == "sbrc" || op == "sbrs" || op == "sbic" || op == "sbis";
}
bool isBranch(const std::string& op) {
  return op[0] == 'b' && op != "bst" && op != "bld" && op != "break";
}

// Cycles when the instruction falls through (for branches: not taken; for skips: no skip).
unsigned baseCycles(const Insn& i) {
  static const std::map<std::string, unsigned> table = {
      {"adiw", 2},  {"sbiw", 2},   {"mul", 2},  {"muls", 2}, {"mulsu", 2}, {"fmul", 2},
      {"fmuls", 2}, {"fmulsu", 2}, {"rjmp", 2}, {"ijmp", 2}, {"jmp", 3},   {"rcall", 3},
      {"icall", 3}, {"call", 4},   {"ret", 4},  {"reti", 4}, {"ld", 2},    {"ldd", 2},
      {"lds", 2},   {"st", 2},     {"std", 2},  {"sts", 2},  {"push", 2},  {"pop", 2},
      {"sbi", 2},   {"cbi", 2},    {"lpm", 3},  {"elpm", 3}, {"spm", 4}};
  auto it = table.find(i.op);
  return it == table.end() ? 1u : it->second;
}

struct Analyzer {
  const std::map<std::string, Function>& fns;

  const Function& fn(const std::string& name) const {
    auto it = fns.find(name);
    if (it == fns.end()) throw std::runtime_error("function <" + name + "> not in the disassembly");
    return it->second;
  }
  std::string nameAt(unsigned addr) const {
    for (const auto& [n, f] : fns)
      if (!f.empty() && f.begin()->first == addr) return n;
    throw std::runtime_error("call into the middle of a function at " + hex(addr));
  }

  // Longest path in cycles from `start` (inclusive) to an instruction for which `stop` holds
  // (inclusive), or to a return when `stop` is empty. nullopt when no path reaches a stop.
  // Paths through an instruction for which `dead` holds end there without reaching a stop.
  std::optional<unsigned> longest(const std::string& name, unsigned start,
                                  const std::function<bool(const Insn&)>& stop,
                                  const std::function<bool(const Insn&)>& dead = {}) const {
    const Function& f = fn(name);
    std::map<unsigned, std::optional<unsigned>> memo;
    std::map<unsigned, bool> onPath;
    std::function<std::optional<unsigned>(unsigned)> walk =
        [&](unsigned a) -> std::optional<unsigned> {
      auto it = f.find(a);
      if (it == f.end()) throw std::runtime_error(name + ": path leaves the function at " + hex(a));
      if (auto m = memo.find(a); m != memo.end()) return m->second;
      if (onPath[a]) throw std::runtime_error(name + ": loop at " + hex(a) + ", cycles unbounded");
      onPath[a] = true;
      const Insn& i = it->second;
      std::optional<unsigned> best;
      auto consider = [&](unsigned cost, std::optional<unsigned> rest) {
        if (rest && (!best || cost + *rest > *best)) best = cost + *rest;
      };
      const unsigned next = a + 2 * i.words;
      const unsigned c = baseCycles(i);
      if (stop ? stop(i) : (i.op == "ret" || i.op == "reti")) {
        best = c;
      } else if (dead && dead(i)) {
        // this path gives up here
      } else if (i.op == "ijmp" || i.op == "icall" || i.op == "eijmp" || i.op == "eicall") {
        throw std::runtime_error(name + ": indirect jump at " + hex(a) + ", cycles unbounded");
      } else if (i.op == "ret" || i.op == "reti") {
        // a return before the stop: this path does not reach it
      } else if (i.op == "rjmp" || i.op == "jmp") {
        consider(c, walk(*i.target));
      } else if (i.op == "rcall" || i.op == "call") {
        const auto callee = longest(nameAt(*i.target), *i.target, {});
        if (!callee) throw std::runtime_error(name + ": callee never returns");
        consider(c + *callee, walk(next));
      } else if (isBranch(i.op)) {
        consider(1, walk(next));
        consider(2, walk(*i.target));
      } else if (isSkip(i.op)) {
        consider(1, walk(next));
        const auto skipped = f.find(next);
        if (skipped == f.end()) throw std::runtime_error(name + ": skip past the end");
        consider(1 + skipped->second.words, walk(next + 2 * skipped->second.words));
      } else {
        consider(c, walk(next));
      }
      onPath[a] = false;
      memo[a] = best;
      return best;
    };
    return walk(start);
  }

  unsigned whole(const std::string& name) const {
    const Function& f = fn(name);
    auto r = longest(name, f.begin()->first, {});
    if (!r) throw std::runtime_error(name + ": no path to a return");
    return *r;
  }
  unsigned until(const std::string& name, const std::string& op, const std::string& args) const {
    const Function& f = fn(name);
    auto r = longest(name, f.begin()->first,
                     [&](const Insn& i) { return i.op == op && i.args.rfind(args, 0) == 0; });
    if (!r) throw std::runtime_error(name + ": no `" + op + " " + args + "` found");
    return *r;
  }
  // Longest stretch with interrupts off that `name` opens itself: from each `cli` to the next
  // `sei` or SREG restore (`out 0x3f, ...`), both inclusive.
  unsigned longestCliSection(const std::string& name) const {
    unsigned worst = 0;
    for (const auto& [a, i] : fn(name)) {
      if (i.op != "cli") continue;
      auto r = longest(name, a, [](const Insn& j) {
        return j.op == "sei" || (j.op == "out" && j.args.rfind("0x3f", 0) == 0);
      });
      if (!r) throw std::runtime_error(name + ": cli at " + hex(a) + " never re-enabled");
      worst = std::max(worst, *r);
    }
    return worst;
  }
};

// The first SPSR read (`in rX, 0x2d`) in main after interrupts are enabled: the SPIF poll.
unsigned mainPollStart(const Analyzer& an) {
  bool enabled = false;
  for (const auto& [a, i] : an.fn("main")) {
    if (i.op == "sei") enabled = true;
    if (enabled && i.op == "in" && i.args.find("0x2d") != std::string::npos) return a;
  }
  throw std::runtime_error("main: no SPSR poll after sei");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: " << argv[0] << " <disassembly.lst> <report.txt> <cycles.h>\n";
    return 2;
  }
  try {
    std::ifstream in(argv[1]);
    if (!in) throw std::runtime_error(std::string("cannot read ") + argv[1]);
    const auto fns = parse(in);
    const Analyzer an{fns};

    // Firmware facts (ATmega168 at 16 MHz; see README.md).
    const unsigned slot = 224;     // 14 us slot
    const unsigned transfer = 41;  // 8 bits at 3.125 MHz = 40.96 cycles
    const unsigned edgeToStart =
        2 + 3 + 4;                    // INT0 edge detector, ADC trigger sync, ADC clock phase
    const unsigned conversion = 54;   // auto-triggered: 13.5 ADC clocks of 4 cycles
    const unsigned response = 4 + 3;  // push PC + jump to vector, then the vector's jmp
    const unsigned multicycle = 3;    // rest of a 4-cycle instruction under way

    const unsigned int0 = an.whole("__vector_1");
    const unsigned adc = an.whole("__vector_21");
    const unsigned adcToSpdr = an.until("__vector_21", "out", "0x2e");
    const unsigned mainOff = an.longestCliSection("main");
    // An interrupt waits for the longer of a multi-cycle instruction under way or a section of
    // main with interrupts off (plus the one instruction that always runs after re-enabling).
    const unsigned wait = std::max(multicycle, mainOff + 4);
    const unsigned latency = response + wait;
    const unsigned cpuPerSlot = 2 * response + int0 + adc;
    const unsigned ready = edgeToStart + conversion + latency + adcToSpdr;
    // main notices SPIF within one pass of its polling loop, then reaches the reply's store into
    // SPDR. Only a status slot clocks that reply, and a status slot has no INT0 edge, so no
    // interrupt of this firmware cuts in between (the slot's own ADC interrupt came before its
    // transfer). After a sample slot main has a whole slot; only its `pending` store is urgent.
    const unsigned pollFirst = mainPollStart(an);
    const auto backToPoll = [&](const Insn& i) { return i.target && *i.target == pollFirst; };
    unsigned loopEnd = pollFirst;
    for (const auto& [a2, i] : an.fn("main"))
      if (a2 > pollFirst && backToPoll(i)) {
        loopEnd = a2;
        break;
      }
    const unsigned pollPass = an.longest("main", pollFirst, backToPoll, [&](const Insn& i) {
                                  return i.addr > loopEnd;
                                }).value_or(0);
    const unsigned toReply =
        an.longest(
              "main", pollFirst,
              [](const Insn& i) { return i.op == "out" && i.args.rfind("0x2e", 0) == 0; },
              backToPoll)
            .value_or(0);
    if (!pollPass || !toReply)
      throw std::runtime_error("main: SPSR poll loop or reply store not found");
    const unsigned mainReply = pollPass + toReply;
    // The reply must be in SPDR before a status slot's transfer can start (`ready` after that
    // slot's start), and a transfer stays inside its slot.
    const unsigned deadline = std::min(slot, slot + ready - mainReply);

    std::ostringstream r;
    r << "seashell firmware worst-case cycles (16 MHz, slot " << slot << " cycles = 14 us)\n"
      << "  INT0 handler          " << int0 << " (+" << response << " entry)\n"
      << "  ADC handler           " << adc << " (+" << response << " entry), SPDR written after "
      << adcToSpdr << "\n"
      << "  main, interrupts off  " << mainOff << " (longest cli section)\n"
      << "  main, SPIF to reply   " << mainReply << " (poll pass " << pollPass << ", path "
      << toReply << ")\n"
      << "  interrupt latency     " << latency << "\n"
      << "  CPU in interrupts     " << cpuPerSlot << " of " << slot << " per slot ("
      << (100 * cpuPerSlot + slot / 2) / slot << " %)\n"
      << "  sample ready          " << ready << " cycles after the INT0 edge\n"
      << "  transfer window       start >= " << ready << ", end <= " << deadline << " (transfer "
      << transfer << ", slack " << int(deadline) - int(ready + transfer) << ")\n";
    std::cout << r.str();
    std::ofstream(argv[2]) << r.str();
    std::ofstream h(argv[3]);
    h << "/* Generated by seashell_avr_cycles from the firmware's disassembly. */\n#pragma once\n"
      << "#define SEASHELL_FW_CYCLES_INT0 " << int0 << "u\n"
      << "#define SEASHELL_FW_CYCLES_ADC " << adc << "u\n"
      << "#define SEASHELL_FW_CYCLES_MAIN_OFF " << mainOff << "u\n"
      << "#define SEASHELL_FW_CYCLES_MAIN_REPLY " << mainReply << "u\n"
      << "#define SEASHELL_FW_CYCLES_PER_SLOT " << cpuPerSlot << "u\n"
      << "#define SEASHELL_FW_CYCLES_READY " << ready << "u\n"
      << "#define SEASHELL_FW_CYCLES_DEADLINE " << deadline << "u\n"
      << "#define SEASHELL_FW_CYCLES_TRANSFER " << transfer << "u\n"
      << "#define SEASHELL_FW_CYCLES_SLOT " << slot << "u\n";
    // The header promises the master a window; the code must keep it, with a fifth of the slot
    // left for main.
    const unsigned perUs = 16;
    if (ready > SEASHELL_SAMPLE_READY_US * perUs ||
        deadline < SEASHELL_TRANSFER_DEADLINE_US * perUs ||
        slot != SEASHELL_SLOT_PERIOD_US * perUs || cpuPerSlot * 5 > slot * 4) {
      std::cerr << "seashell firmware: the interrupt path does not keep wire_protocol.h's window ("
                << SEASHELL_SAMPLE_READY_US << " us to " << SEASHELL_TRANSFER_DEADLINE_US
                << " us after the edge) or leaves main less than 20 % of the slot\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "seashell_avr_cycles: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
