#include "launch/report.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace firl::launch {

namespace fs = std::filesystem;

size_t Table::col(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  throw std::runtime_error(path + ": no column '" + name + "'");
}
bool Table::has(const std::string& name) const {
  for (const auto& h : header)
    if (h == name) return true;
  return false;
}

Table read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  Table t;
  t.path = path;
  std::string line;
  size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (t.header.empty()) {
      t.header = cells;
      continue;
    }
    if (cells.size() != t.header.size())
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(t.header.size()) +
                               " columns, got " + std::to_string(cells.size()));
    std::vector<double> row;
    for (const auto& c : cells) {
      char* end = nullptr;
      double v = std::strtod(c.c_str(), &end);
      if (end == c.c_str()) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a number: '" + c + "'");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
  }
  if (t.header.empty()) throw std::runtime_error(path + ": empty file");
  return t;
}

bool run_gnuplot(const std::string& script_path) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    std::fprintf(stderr, "[firl] gnuplot is not installed: plots skipped (apt-get install gnuplot-nox)\n");
    return false;
  }
  const std::string cmd = "gnuplot '" + script_path + "' 2>'" + script_path + ".log'";
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "[firl] gnuplot failed on %s (see %s.log)\n", script_path.c_str(), script_path.c_str());
    return false;
  }
  return true;
}

namespace {

struct MeanStd {
  double mean = 0, std = 0;
};
MeanStd mean_std(const std::vector<double>& v) {
  MeanStd m;
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= v.size();
  for (double x : v) m.std += (x - m.mean) * (x - m.mean);
  m.std = v.size() > 1 ? std::sqrt(m.std / (v.size() - 1)) : 0.0;
  return m;
}

// Writes one plot as PNG and SVG: `body` is the gnuplot plot command for `data`.
void plot(const std::string& dir, const std::string& name, const std::string& title, const std::string& xlabel,
          const std::string& ylabel, const std::string& body) {
  fs::create_directories(dir);
  const std::string script = dir + "/" + name + ".gp";
  std::ofstream gp(script);
  gp << "set datafile separator ','\nset key outside right\nset grid\n"
     << "set title '" << title << "'\nset xlabel '" << xlabel << "'\nset ylabel '" << ylabel << "'\n"
     << "set terminal pngcairo size 1000,560 font ',11'\nset output '" << dir << "/" << name << ".png'\n"
     << body << "\n"
     << "set terminal svg size 1000,560 dynamic\nset output '" << dir << "/" << name << ".svg'\nreplot\n";
  gp.close();
  run_gnuplot(script);
}

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf"};

}  // namespace

bool plot_training(const std::string& run_dir) {
  const std::string csv = run_dir + "/train_episodes.csv";
  Table t = read_csv(csv);
  (void)t.col("coverage");
  const std::string dir = run_dir + "/plots";
  plot(dir, "train_coverage", "Training: coverage per episode (mean over the episode)", "episode", "coverage",
       "plot '" + csv + "' skip 1 using 1:3 with linespoints lw 2 pt 7 ps 0.5 lc rgb '#1f77b4' title 'coverage'");
  plot(dir, "train_reward", "Training: mean reward per episode", "episode", "reward",
       "plot '" + csv + "' skip 1 using 1:4 with linespoints lw 2 pt 7 ps 0.5 lc rgb '#d62728' title 'reward'");
  return fs::exists(dir + "/train_coverage.png");
}

void write_eval_report(const std::string& out_dir, const std::vector<EvalRun>& runs) {
  fs::create_directories(out_dir + "/plots");
  nlohmann::json index = nlohmann::json::array();
  for (const auto& r : runs) index.push_back({{"label", r.label}, {"scenario", r.scenario}, {"dir", r.dir}});
  std::ofstream(out_dir + "/eval_index.json") << index.dump(2) << "\n";

  std::vector<std::string> scenarios, labels;
  for (const auto& r : runs) {
    if (std::find(scenarios.begin(), scenarios.end(), r.scenario) == scenarios.end()) scenarios.push_back(r.scenario);
    if (std::find(labels.begin(), labels.end(), r.label) == labels.end()) labels.push_back(r.label);
  }
  nlohmann::json summary;
  std::ostringstream md;
  md << "# Evaluation summary\n\n"
     << "Mean ± standard deviation over runs. *final*: at the last round; *mean*: averaged over the rounds of a run.\n\n"
     << "| method | scenario | runs | coverage final | coverage mean | inside final | inside mean | zone coverage final (per zone) |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& sc : scenarios) {
    // Per label: time series (mean, std per round) of coverage, inside and zones.
    struct Series {
      std::string label;
      std::vector<MeanStd> cov, ins;
      std::vector<std::vector<MeanStd>> zone_cov;
    };
    std::vector<Series> all;
    size_t rounds = 0;
    for (const auto& label : labels) {
      // Every run folder of this (method, scenario) — several seeds pool into one.
      std::vector<Table> tables;
      nlohmann::json dirs = nlohmann::json::array();
      for (const auto& r : runs)
        if (r.scenario == sc && r.label == label) {
          tables.push_back(read_csv(r.dir + "/steps.csv"));
          dirs.push_back(r.dir);
        }
      if (tables.empty()) continue;
      const Table& t = tables.front();
      const size_t ce = t.col("episode"), cc = t.col("coverage"), ci = t.col("inside");
      std::vector<size_t> zc;
      for (int z = 0; t.has("zone" + std::to_string(z) + "_coverage"); ++z) zc.push_back(t.col("zone" + std::to_string(z) + "_coverage"));
      for (const auto& other : tables)
        if (other.header != t.header) throw std::runtime_error(other.path + ": columns differ from " + t.path);
      // Rows grouped by run: (folder, episode).
      std::map<long, std::vector<const std::vector<double>*>> eps;
      for (size_t f = 0; f < tables.size(); ++f)
        for (const auto& row : tables[f].rows) eps[static_cast<long>(f) * 100000000L + static_cast<long>(row[ce])].push_back(&row);
      const EvalRun r{label, sc, dirs.size() == 1 ? dirs[0].get<std::string>() : std::string()};
      size_t n_rounds = 0;
      for (const auto& [e, rows] : eps) n_rounds = std::max(n_rounds, rows.size());
      rounds = std::max(rounds, n_rounds);
      Series s;
      s.label = r.label;
      s.zone_cov.resize(zc.size());
      for (size_t k = 0; k < n_rounds; ++k) {
        std::vector<double> c, in;
        std::vector<std::vector<double>> z(zc.size());
        for (const auto& [e, rows] : eps) {
          if (k >= rows.size()) continue;
          c.push_back((*rows[k])[cc]);
          in.push_back((*rows[k])[ci]);
          for (size_t q = 0; q < zc.size(); ++q) z[q].push_back((*rows[k])[zc[q]]);
        }
        s.cov.push_back(mean_std(c));
        s.ins.push_back(mean_std(in));
        for (size_t q = 0; q < zc.size(); ++q) s.zone_cov[q].push_back(mean_std(z[q]));
      }
      // Per-run statistics for the summary.
      std::vector<double> cf, cm, inf, inm;
      std::vector<std::vector<double>> zf(zc.size()), zi(zc.size());
      std::vector<double> balance;
      for (const auto& [e, rows] : eps) {
        const auto& last = *rows.back();
        cf.push_back(last[cc]);
        inf.push_back(last[ci]);
        double a = 0, b = 0;
        for (const auto* row : rows) {
          a += (*row)[cc];
          b += (*row)[ci];
        }
        cm.push_back(a / rows.size());
        inm.push_back(b / rows.size());
        for (size_t q = 0; q < zc.size(); ++q) {
          zf[q].push_back(last[zc[q]]);
          zi[q].push_back(last[t.col("zone" + std::to_string(q) + "_inside")]);
        }
        if (zc.size() >= 2) balance.push_back(std::fabs(last[zc[0]] - last[zc[1]]));
      }
      auto js = [](const MeanStd& m) { return nlohmann::json{{"mean", m.mean}, {"std", m.std}}; };
      nlohmann::json e = {{"runs", eps.size()},
                          {"rounds", n_rounds},
                          {"coverage_final", js(mean_std(cf))},
                          {"coverage_mean", js(mean_std(cm))},
                          {"inside_final", js(mean_std(inf))},
                          {"inside_mean", js(mean_std(inm))},
                          {"dirs", dirs}};
      std::string zone_text = "–";
      if (!zc.empty()) {
        e["zones"] = nlohmann::json::array();
        zone_text.clear();
        for (size_t q = 0; q < zc.size(); ++q) {
          e["zones"].push_back({{"coverage_final", js(mean_std(zf[q]))}, {"inside_final", js(mean_std(zi[q]))}});
          char buf[64];
          std::snprintf(buf, sizeof buf, "%s%.3f", q ? " / " : "", mean_std(zf[q]).mean);
          zone_text += buf;
        }
        e["zone_balance_final"] = js(mean_std(balance));
        char buf[64];
        std::snprintf(buf, sizeof buf, " (Δ %.3f)", mean_std(balance).mean);
        zone_text += buf;
      }
      summary[sc][r.label] = e;
      char line[512];
      const MeanStd a = mean_std(cf), b = mean_std(cm), c2 = mean_std(inf), d = mean_std(inm);
      std::snprintf(line, sizeof line, "| %s | %s | %zu | %.3f ± %.3f | %.3f ± %.3f | %.1f ± %.1f | %.1f ± %.1f | %s |\n",
                    r.label.c_str(), sc.c_str(), eps.size(), a.mean, a.std, b.mean, b.std, c2.mean, c2.std, d.mean,
                    d.std, zone_text.c_str());
      md << line;
      all.push_back(std::move(s));
    }
    // Time series CSV: round, then per label coverage mean/std, inside mean/std, zone coverages.
    const std::string ts = out_dir + "/timeseries_" + sc + ".csv";
    std::ofstream o(ts);
    o << "round";
    for (const auto& s : all) {
      o << ',' << s.label << "_coverage_mean," << s.label << "_coverage_std," << s.label << "_inside_mean," << s.label
        << "_inside_std";
      for (size_t q = 0; q < s.zone_cov.size(); ++q) o << ',' << s.label << "_zone" << q << "_coverage_mean";
    }
    o << '\n';
    for (size_t k = 0; k < rounds; ++k) {
      o << k;
      for (const auto& s : all) {
        auto at = [&](const std::vector<MeanStd>& v) { return k < v.size() ? v[k] : MeanStd{}; };
        o << ',' << at(s.cov).mean << ',' << at(s.cov).std << ',' << at(s.ins).mean << ',' << at(s.ins).std;
        for (const auto& z : s.zone_cov) o << ',' << at(z).mean;
      }
      o << '\n';
    }
    o.close();
    // Plots: coverage and inside over time (mean line, band of one standard deviation).
    auto series_plot = [&](const std::string& what, const std::string& ylabel) {
      std::string body = "plot ";
      size_t colno = 2;
      for (size_t i = 0; i < all.size(); ++i) {
        const size_t base = colno + (what == "coverage" ? 0 : 2);
        const std::string c = kColours[i % 7];
        body += std::string(i ? ", " : "") + "'" + ts + "' skip 1 using 1:($" + std::to_string(base) + "-$" +
                std::to_string(base + 1) + "):($" + std::to_string(base) + "+$" + std::to_string(base + 1) +
                ") with filledcurves fs transparent solid 0.15 noborder lc rgb '" + c + "' notitle, '" + ts +
                "' skip 1 using 1:" + std::to_string(base) + " with lines lw 2 lc rgb '" + c + "' title '" +
                all[i].label + "'";
        colno += 4 + all[i].zone_cov.size();
      }
      plot(out_dir + "/plots", what + "_" + sc, sc + ": " + what + " over time (mean ± std over runs)", "round", ylabel,
           body);
    };
    series_plot("coverage", "coverage");
    series_plot("inside", "agents inside");
    // Two zones: each zone's coverage over time, per method.
    if (!all.empty() && all[0].zone_cov.size() >= 2) {
      std::string body = "plot ";
      size_t colno = 2;
      for (size_t i = 0; i < all.size(); ++i) {
        const std::string c = kColours[i % 7];
        for (size_t q = 0; q < all[i].zone_cov.size(); ++q)
          body += std::string(i || q ? ", " : "") + "'" + ts + "' skip 1 using 1:" + std::to_string(colno + 4 + q) +
                  " with lines lw 2 dt " + std::to_string(q + 1) + " lc rgb '" + c + "' title '" + all[i].label +
                  " zone " + std::to_string(q) + "'";
        colno += 4 + all[i].zone_cov.size();
      }
      plot(out_dir + "/plots", "zones_" + sc, sc + ": coverage of each zone (balance)", "round", "zone coverage", body);
    }
  }
  std::ofstream(out_dir + "/summary.json") << summary.dump(2) << "\n";
  md << "\nPlots: `plots/coverage_<scenario>.png`, `plots/inside_<scenario>.png`, `plots/zones_two-zones.png`. "
        "Per-round means: `timeseries_<scenario>.csv`.\n";
  std::ofstream(out_dir + "/summary.md") << md.str();
}

void redo_eval_report(const std::string& out_dir) {
  std::ifstream in(out_dir + "/eval_index.json");
  if (!in) throw std::runtime_error(out_dir + "/eval_index.json: not an evaluation folder");
  nlohmann::json j = nlohmann::json::parse(in);
  std::vector<EvalRun> runs;
  for (const auto& e : j) runs.push_back({e.at("label"), e.at("scenario"), e.at("dir")});
  write_eval_report(out_dir, runs);
}

}  // namespace firl::launch
