#include "bench_report.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common_options.hpp"
#include "image.hpp"

namespace bccray::cli {

namespace {

const char* kLatticeTitles[][2] = {
    {"cc", "CC N^3"},
    {"bcc-equivalent", "BCC, 70.7% of the samples"},
    {"bcc-same-samples", "BCC, same sample count"},
    {"cc-volume", "CC volume"},
    {"bcc-resampled", "BCC resampled from it, 70.7% of the samples"},
};

std::string title(const std::string& lattice)
{
    for (const auto& t : kLatticeTitles)
        if (lattice == t[0])
            return t[1];
    return lattice;
}

double timeRatio(const BenchRow& r)
{
    return r.refMs > 0.0 ? r.renderMs / r.refMs : 0.0;
}

double msamplesPerS(const BenchRow& r)
{
    return r.renderMs > 0.0 ? double(r.samples) / r.renderMs / 1e3 : 0.0;
}

std::string csvField(const std::string& s)
{
    if (s.find_first_of(",\"\n") == std::string::npos)
        return s;
    std::string q = "\"";
    for (char c : s)
        q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

std::string csv(const std::vector<BenchRow>& rows)
{
    std::ostringstream o;
    o << "grid,lattice,interp,res,lattice_samples,stored_samples,step,step_label,backend,device,render_ms,"
         "render_ms_min,render_ms_max,wall_ms,fetch_bound_ms,cc_trilinear_ms,time_vs_cc_trilinear,samples,"
         "msamples_per_s,rms,max_err,image_rmse,image_psnr\n";
    for (const BenchRow& r : rows)
        o << r.grid << ',' << r.lattice << ',' << r.interp << ',' << r.res << ',' << r.latticeSamples << ','
          << r.storedSamples << ',' << fmt("%.5f", r.step) << ',' << r.stepLabel << ',' << r.backend << ','
          << csvField(r.device) << ',' << fmt("%.3f", r.renderMs) << ',' << fmt("%.3f", r.renderMsMin) << ','
          << fmt("%.3f", r.renderMsMax) << ',' << fmt("%.3f", r.wallMs) << ',' << fmt("%.3f", r.fetchBoundMs) << ','
          << fmt("%.3f", r.refMs) << ',' << fmt("%.4f", timeRatio(r)) << ',' << r.samples << ',' << fmt("%.2f", msamplesPerS(r)) << ',' << fmt("%.6f", r.rms) << ','
          << fmt("%.6f", r.maxErr) << ',' << fmt("%.6f", r.imageRmse) << ',' << fmt("%.3f", r.imagePsnr) << '\n';
    return o.str();
}

std::string resultsJson(const BenchMeta& m, const std::vector<BenchRow>& rows)
{
    nlohmann::json j;
    j["meta"] = {{"device", m.device},   {"width", m.width},   {"height", m.height},
                 {"repeats", m.repeats}, {"points", m.points}, {"seed", m.seed},
                 {"truth_step", m.truthStep}, {"quick", m.quick}, {"volume", m.volume}};
    j["rows"] = nlohmann::json::array();
    for (const BenchRow& r : rows)
        j["rows"].push_back({{"grid", r.grid},
                             {"lattice", r.lattice},
                             {"interp", r.interp},
                             {"res", r.res},
                             {"lattice_samples", r.latticeSamples},
                             {"stored_samples", r.storedSamples},
                             {"step", r.step},
                             {"step_label", r.stepLabel},
                             {"backend", r.backend},
                             {"device", r.device},
                             {"render_ms", r.renderMs},
                             {"render_ms_min", r.renderMsMin},
                             {"render_ms_max", r.renderMsMax},
                             {"wall_ms", r.wallMs},
                             {"fetch_bound_ms", r.fetchBoundMs},
                             {"cc_trilinear_ms", r.refMs},
                             {"time_vs_cc_trilinear", timeRatio(r)},
                             {"samples", r.samples},
                             {"msamples_per_s", msamplesPerS(r)},
                             {"rms", r.rms},
                             {"max_err", r.maxErr},
                             {"image_rmse", r.imageRmse},
                             {"image_psnr", r.imagePsnr}});
    return j.dump(1) + "\n";
}

const BenchRow* find(const std::vector<BenchRow>& rows, int res, const std::string& lattice, const std::string& interp,
                     const std::string& backend, double step)
{
    for (const BenchRow& r : rows)
        if (r.res == res && r.lattice == lattice && r.interp == interp && r.backend == backend &&
            (step < 0.0 || std::abs(r.step - step) < 1e-9))
            return &r;
    return nullptr;
}

std::string tables(const BenchMeta& m, const std::vector<BenchRow>& rows)
{
    std::ostringstream o;
    const bool file = !m.volume.empty();
    if (file)
        o << "# bccray bench --volume\n\nDevice: " << m.device << ". " << m.width << "x" << m.height << ", " << m.volume
          << " and its BCC resampling, view at cos(theta) = 0.9366 to z, early ray termination at 0.99, "
             "post-classification, unshaded. Times: median of "
          << m.repeats << " after a warm-up (Vulkan: GPU timestamps), [min-max]. Steps in units of the volume's "
          << "smallest CC spacing. There is no analytic function: no reconstruction error (RMS/max '-'); image "
             "RMSE/PSNR: float RGB against CC trilinear at step "
          << m.truthStep << " on the original CC data. Time ratios: against CC trilinear at step 0.5, timed "
             "alternately with each configuration.\n";
    else
    o << "# bccray bench\n\nDevice: " << m.device << ". " << m.width << "x" << m.height
      << ", Marschner-Lobb, view at cos(theta) = 0.9366 to z, early ray termination at 0.99, post-classification. "
      << "Times: median of " << m.repeats << " after a warm-up (Vulkan: GPU timestamps), [min-max]. "
      << "Steps (sample rates) in units of T = 2/N for every lattice of resolution N. RMS/max: reconstruction against "
      << "the analytic function at " << m.points << " random points (seed " << m.seed << "). Image RMSE/PSNR: float "
      << "RGB against the analytic function raymarched at step " << m.truthStep << ". Fetch-bound: the same render "
      << "with the scheme's fetches and no interpolation arithmetic. Time ratios: against CC trilinear at step 0.5 "
      << "of the same N, timed alternately with each configuration (robust to drift of the machine's speed).\n";
    std::vector<int> resList;
    std::vector<std::string> backends;
    for (const BenchRow& r : rows) {
        if (std::find(resList.begin(), resList.end(), r.res) == resList.end())
            resList.push_back(r.res);
        if (std::find(backends.begin(), backends.end(), r.backend) == backends.end())
            backends.push_back(r.backend);
    }
    for (const std::string& be : backends)
        for (int N : resList) {
            std::vector<const BenchRow*> sel;
            for (const BenchRow& r : rows)
                if (r.res == N && r.backend == be)
                    sel.push_back(&r);
            std::stable_sort(sel.begin(), sel.end(), [](const BenchRow* a, const BenchRow* b) {
                if (std::abs(a->step - b->step) > 1e-9)
                    return a->step > b->step;
                return a->renderMs < b->renderMs;
            });
            o << "\n## " << (file ? m.volume : "N = " + std::to_string(N)) << ", " << be << "\n\n"
              << "| Grid | Lattice | Interpolator | Samplerate | Rendering time ms | Msamples/s | fetch-bound ms | "
                 "RMS | max | image RMSE | PSNR dB |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
            for (const BenchRow* r : sel)
                o << "| " << (r->grid == "cc" ? "CC" : "BCC") << " | " << title(r->lattice) << " | " << r->interp
                  << " | " << fmt("%.5f", r->step) << " | " << fmt("%.1f", r->renderMs) << " ["
                  << fmt("%.1f", r->renderMsMin) << "-" << fmt("%.1f", r->renderMsMax) << "] | "
                  << fmt("%.1f", msamplesPerS(*r)) << " | "
                  << (r->backend == "vulkan" && r->fetchBoundMs > 0.0 ? fmt("%.1f", r->fetchBoundMs) : std::string("-"))
                  << " | "
                  << (file ? std::string("-") : fmt("%.4f", r->rms)) << " | "
                  << (file ? std::string("-") : fmt("%.4f", r->maxErr)) << " | " << fmt("%.4f", r->imageRmse)
                  << " | " << fmt("%.2f", r->imagePsnr) << " |\n";
        }
    // Equal budgets: every scheme at step 0.5 (plane-locked ones at their own step) against CC
    // trilinear at step 0.5 of the same resolution and backend; times are paired (each row's
    // reference was timed alternately with it).
    for (const std::string& be : backends)
        for (int N : resList) {
            const BenchRow* ref = find(rows, N, file ? "cc-volume" : "cc", "trilinear", be, 0.5);
            if (!ref)
                continue;
            o << "\n## Relative to CC trilinear at step 0.5, " << (file ? m.volume : "N = " + std::to_string(N)) << ", "
              << be << "\n\n"
              << "| Lattice | Interpolator | Samplerate | time x | RMS x | image RMSE x |\n|---|---|---|---|---|---|\n";
            for (const BenchRow& r : rows) {
                if (r.res != N || r.backend != be || !(r.stepLabel == "locked" || std::abs(r.step - 0.5) < 1e-9))
                    continue;
                o << "| " << title(r.lattice) << " | " << r.interp << " | " << fmt("%.3f", r.step) << " | "
                  << fmt("%.2f", timeRatio(r)) << " | " << (file ? std::string("-") : fmt("%.2f", r.rms / ref->rms)) << " | "
                  << fmt("%.2f", r.imageRmse / ref->imageRmse) << " |\n";
            }
        }
    for (const std::string& be : backends) {
        o << "\n## Pareto fronts (time against image RMSE, all resolutions), " << be << "\n\n"
          << "Times are the paired ratio to CC trilinear times that reference's median over the run, "
             "which takes the machine's drift out.\n\n";
        for (const auto& t : kLatticeTitles) {
            const auto front = paretoFront(rows, t[0], be);
            if (front.empty())
                continue;
            o << "- " << t[1] << ":";
            for (std::size_t i : front)
                o << " " << rows[i].interp << (rows[i].res > 0 ? " N=" + std::to_string(rows[i].res) : std::string())
                  << " step " << fmt("%.3f", rows[i].step) << " ("
                  << fmt("%.0f", steadyMs(rows, rows[i])) << " ms, " << fmt("%.4f", rows[i].imageRmse) << ");";
            o << "\n";
        }
    }
    return o.str();
}

// A string inside a single-quoted gnuplot string: quotes doubled, so that names from a results
// file cannot end the string (or run commands).
std::string gnuplotQuoted(const std::string& s)
{
    std::string q;
    for (char c : s) {
        if (c == '\'')
            q += '\'';
        if (c != '\n' && c != '\r')
            q += c;
    }
    return q;
}

Result<void> plot(const std::string& dir, const BenchMeta& m, const std::vector<BenchRow>& rows)
{
    // Time from the Vulkan backend where it ran, else the CPU's.
    std::string be = "cpu";
    for (const BenchRow& r : rows)
        if (r.backend == "vulkan")
            be = "vulkan";
    std::string script = "set terminal pngcairo size 1000,700 font 'sans,11'\n"
                         "set output '" + gnuplotQuoted(dir) + "/time_vs_error.png.tmp'\n"
                         "set title 'bccray bench: " + gnuplotQuoted(m.volume.empty() ? std::string("Marschner-Lobb") : m.volume) + ", " + std::to_string(m.width) + "x" +
                         std::to_string(m.height) + ", " + gnuplotQuoted(m.device) + " (" + be + ")' noenhanced\n"
                         "set xlabel 'render time (ms; paired with CC trilinear, drift removed)'\n"
                         "set ylabel '" + (m.volume.empty() ? std::string("image RMSE against the analytic render") : "image RMSE against CC trilinear at step " + fmt("%g", m.truthStep)) + "'\n"
                         "set logscale y\nset ytics add (0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.15, 0.2, 0.3)\n"
                         "set grid\nset key top right\n"
                         "set autoscale xfix\nset autoscale yfix\n"
                         "set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n";
    const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};
    static_assert(std::size(colours) == std::size(kLatticeTitles));
    std::string plots;
    int c = 0;
    for (const auto& t : kLatticeTitles) {
        std::string pts, front;
        for (const BenchRow& r : rows)
            if (r.lattice == t[0] && r.backend == be)
                pts += fmt("%.4f", steadyMs(rows, r)) + " " + fmt("%.6f", r.imageRmse) + "\n";
        for (std::size_t i : paretoFront(rows, t[0], be))
            front += fmt("%.4f", steadyMs(rows, rows[i])) + " " + fmt("%.6f", rows[i].imageRmse) + "\n";
        if (pts.empty())
            continue;
        const std::string pf = dir + "/plot_" + t[0] + ".dat", ff = dir + "/front_" + t[0] + ".dat";
        if (auto e = saveText(pf, pts); !e)
            return e;
        if (auto e = saveText(ff, front); !e)
            return e;
        plots += std::string(plots.empty() ? "plot " : ", ") + "'" + gnuplotQuoted(pf) + "' with points pt 7 ps 1.2 lc rgb '" +
                 colours[c] + "' title '" + t[1] + "', '" + gnuplotQuoted(ff) + "' with lines lw 2 lc rgb '" + colours[c] +
                 "' title 'Pareto front, " + t[1] + "'";
        ++c;
    }
    if (plots.empty())
        return {};
    script += plots + "\n";
    const std::string gp = dir + "/time_vs_error.gp";
    if (auto e = saveText(gp, script); !e)
        return e;
    auto shellQuoted = [](const std::string& x) {
        std::string q = "'";
        for (char ch : x)
            q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
        return q + "'";
    };
    const std::string cmd = "gnuplot " + shellQuoted(gp) + " 2>" + shellQuoted(dir + "/gnuplot.log");
    if (std::system(cmd.c_str()) != 0)
        return fail("gnuplot failed (Debian: gnuplot-nox); see " + dir + "/gnuplot.log; the tables are written");
    std::error_code ec;
    std::filesystem::rename(dir + "/time_vs_error.png.tmp", dir + "/time_vs_error.png", ec);
    if (ec)
        return fail("cannot move the plot into place: " + ec.message());
    std::filesystem::remove(dir + "/gnuplot.log", ec);
    return {};
}

} // namespace

double steadyMs(const std::vector<BenchRow>& rows, const BenchRow& r)
{
    std::vector<double> refs;
    for (const BenchRow& o : rows)
        if (o.backend == r.backend && o.res == r.res && o.refMs > 0.0)
            refs.push_back(o.refMs);
    if (refs.empty() || r.refMs <= 0.0)
        return r.renderMs;
    std::sort(refs.begin(), refs.end());
    const std::size_t n = refs.size();
    const double median = n % 2 ? refs[n / 2] : 0.5 * (refs[n / 2 - 1] + refs[n / 2]);
    return r.renderMs / r.refMs * median;
}

std::vector<std::size_t> paretoFront(const std::vector<BenchRow>& rows, const std::string& lattice,
                                     const std::string& backend)
{
    std::vector<std::size_t> idx;
    std::vector<double> ms(rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i)
        if (rows[i].lattice == lattice && rows[i].backend == backend) {
            idx.push_back(i);
            ms[i] = steadyMs(rows, rows[i]);
        }
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
        if (ms[a] != ms[b])
            return ms[a] < ms[b];
        return rows[a].imageRmse < rows[b].imageRmse;
    });
    std::vector<std::size_t> front;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i : idx)
        if (rows[i].imageRmse < best) {
            front.push_back(i);
            best = rows[i].imageRmse;
        }
    return front;
}

Result<std::vector<BenchRow>> readBenchRows(const std::string& path, BenchMeta* meta)
{
    std::ifstream in(path);
    if (!in)
        return fail("cannot open '" + path + "'");
    try {
        const nlohmann::json j = nlohmann::json::parse(in);
        const auto& m = j.at("meta");
        meta->device = m.at("device").get<std::string>();
        meta->width = m.at("width").get<int>();
        meta->height = m.at("height").get<int>();
        meta->repeats = m.at("repeats").get<int>();
        meta->points = m.at("points").get<std::size_t>();
        meta->seed = m.at("seed").get<std::uint64_t>();
        meta->truthStep = m.at("truth_step").get<double>();
        meta->quick = m.at("quick").get<bool>();
        meta->volume = m.value("volume", std::string());
        std::vector<BenchRow> rows;
        for (const auto& r : j.at("rows")) {
            BenchRow b;
            b.grid = r.at("grid").get<std::string>();
            b.lattice = r.at("lattice").get<std::string>();
            b.interp = r.at("interp").get<std::string>();
            b.res = r.at("res").get<int>();
            b.latticeSamples = r.at("lattice_samples").get<std::size_t>();
            b.storedSamples = r.at("stored_samples").get<std::size_t>();
            b.step = r.at("step").get<double>();
            b.stepLabel = r.at("step_label").get<std::string>();
            b.backend = r.at("backend").get<std::string>();
            b.device = r.at("device").get<std::string>();
            b.renderMs = r.at("render_ms").get<double>();
            b.renderMsMin = r.at("render_ms_min").get<double>();
            b.renderMsMax = r.at("render_ms_max").get<double>();
            b.wallMs = r.at("wall_ms").get<double>();
            b.fetchBoundMs = r.at("fetch_bound_ms").get<double>();
            b.refMs = r.at("cc_trilinear_ms").get<double>();
            b.samples = r.at("samples").get<std::uint64_t>();
            b.rms = r.at("rms").get<double>();
            b.maxErr = r.at("max_err").get<double>();
            b.imageRmse = r.at("image_rmse").get<double>();
            b.imagePsnr = r.at("image_psnr").get<double>();
            rows.push_back(std::move(b));
        }
        return rows;
    } catch (const nlohmann::json::exception& e) {
        return fail(path + ": not a bccray bench results.json: " + e.what());
    }
}

Result<void> writeBenchReport(const std::string& dir, const BenchMeta& meta, const std::vector<BenchRow>& rows)
{
    if (auto e = saveText(dir + "/results.csv", csv(rows)); !e)
        return e;
    if (auto e = saveText(dir + "/results.json", resultsJson(meta, rows)); !e)
        return e;
    if (auto e = saveText(dir + "/tables.md", tables(meta, rows)); !e)
        return e;
    return plot(dir, meta, rows);
}

} // namespace bccray::cli
