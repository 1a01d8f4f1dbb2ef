#include "scene.hpp"

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cstdint>
#include <limits>
#include <sstream>

#include "args.hpp"
#include "prefilter.hpp"

namespace bccray::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// How a value is spelled: on the command line always as text or a number; in JSON as below.
enum class Kind
{
    Number,  // double
    Integer, // int
    Text,    // string
    Vec3,    // "x,y,z"    <-> [x, y, z]
    Size,    // "WxH"      <-> [w, h]
    Path,    // a file     <-> a string, relative to the scene file
    Tf,      // a file or JSON text <-> "file" | [[v, r, g, b, a], ...]
    Seed,    // "" or a uint32 <-> null | integer
    Box,     // "x0,y0,z0,x1,y1,z1" <-> [x0, y0, z0, x1, y1, z1]
    Planes,  // "a,b,c,d;..." <-> [[a, b, c, d], ...]
};

struct Field
{
    const char* flag; // command-line flag
    const char* key;  // JSON path, '.' between levels
    Kind kind;
    void* (*ref)(RenderOptions&);
};

#define BCC_FIELD(flag, key, kind, member) \
    Field{flag, key, Kind::kind, [](RenderOptions& o) -> void* { return &o.member; }}

const Field kFields[] = {
    BCC_FIELD("--volume", "volume.file", Path, volume.file),
    BCC_FIELD("--raw-dims", "volume.raw.dims", Vec3, volume.rawDims),
    BCC_FIELD("--raw-type", "volume.raw.type", Text, volume.rawType),
    BCC_FIELD("--raw-endian", "volume.raw.endian", Text, volume.rawEndian),
    BCC_FIELD("--raw-spacing", "volume.raw.spacing", Vec3, volume.rawSpacing),
    BCC_FIELD("--synth", "volume.synth", Text, volume.synth),
    BCC_FIELD("--res", "volume.res", Integer, volume.res),
    BCC_FIELD("--filter", "volume.filter", Text, volume.filter),
    BCC_FIELD("--non-finite", "volume.non_finite", Text, volume.nonFinite),
    BCC_FIELD("--grid", "grid", Text, volume.grid),
    BCC_FIELD("--interp", "interp", Text, volume.interp),
    BCC_FIELD("--azimuth", "camera.azimuth", Number, orbit.azimuthDeg),
    BCC_FIELD("--elevation", "camera.elevation", Number, orbit.elevationDeg),
    BCC_FIELD("--distance", "camera.distance", Number, orbit.distance),
    BCC_FIELD("--fov", "camera.fov", Number, orbit.fovDeg),
    BCC_FIELD("--eye", "camera.eye", Vec3, eye),
    BCC_FIELD("--center", "camera.center", Vec3, center),
    BCC_FIELD("--up", "camera.up", Vec3, up),
    BCC_FIELD("--tf", "transfer_function", Tf, tf),
    BCC_FIELD("--shading", "shading.model", Text, shading),
    BCC_FIELD("--gradients", "shading.gradients", Text, gradients),
    BCC_FIELD("--ambient", "shading.ambient", Number, light.ambient),
    BCC_FIELD("--diffuse", "shading.diffuse", Number, light.diffuse),
    BCC_FIELD("--specular", "shading.specular", Number, light.specular),
    BCC_FIELD("--shininess", "shading.shininess", Integer, light.shininess),
    BCC_FIELD("--classification", "classification", Text, classification),
    BCC_FIELD("--mode", "mode", Text, mode),
    BCC_FIELD("--iso", "iso", Number, iso),
    BCC_FIELD("--iso-color", "iso_color", Vec3, isoColor),
    BCC_FIELD("--step", "step", Number, step),
    BCC_FIELD("--size", "size", Size, size),
    BCC_FIELD("--background", "background", Vec3, background),
    BCC_FIELD("--ert", "ert", Number, ert),
    BCC_FIELD("--adaptive", "adaptive", Number, adaptive),
    BCC_FIELD("--adaptive-depth", "adaptive_depth", Integer, adaptiveDepth),
    BCC_FIELD("--jitter", "jitter", Seed, jitter),
    BCC_FIELD("--shear-axis", "shear.axis", Text, shear.axis),
    BCC_FIELD("--shear-sign", "shear.sign", Text, shear.sign),
    BCC_FIELD("--clip-box", "clip.box", Box, clipBox),
    BCC_FIELD("--clip-planes", "clip.planes", Planes, clipPlanes),
};
#undef BCC_FIELD

template <class T>
T& at(const Field& f, RenderOptions& o)
{
    return *static_cast<T*>(f.ref(o));
}

template <class T>
const T& at(const Field& f, const RenderOptions& o)
{
    return *static_cast<const T*>(f.ref(const_cast<RenderOptions&>(o)));
}

void copyField(const Field& f, const RenderOptions& from, RenderOptions& to)
{
    switch (f.kind) {
    case Kind::Number: at<double>(f, to) = at<double>(f, from); break;
    case Kind::Integer: at<int>(f, to) = at<int>(f, from); break;
    default: at<std::string>(f, to) = at<std::string>(f, from); break;
    }
}

std::string number(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

const Field* fieldForKey(const std::string& key)
{
    for (const Field& f : kFields)
        if (key == f.key)
            return &f;
    return nullptr;
}

bool isPrefixOfAField(const std::string& key)
{
    for (const Field& f : kFields)
        if (std::string(f.key).rfind(key + ".", 0) == 0)
            return true;
    return false;
}

// Reads the value `v` of field `f` from a scene file in directory `dir`.
Result<void> readField(const Field& f, const json& v, const fs::path& dir, RenderOptions& o)
{
    const std::string key = f.key;
    auto wrong = [&](const char* what) { return fail("key '" + key + "' must be " + what); };
    auto numberOk = [](const json& x) { return x.is_number() && std::isfinite(x.get<double>()); };
    switch (f.kind) {
    case Kind::Number:
        if (!numberOk(v))
            return wrong("a number");
        at<double>(f, o) = v.get<double>();
        return {};
    case Kind::Integer:
        if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(INT32_MAX)) ||
            v.get<std::int64_t>() < std::numeric_limits<int>::min() || v.get<std::int64_t>() > std::numeric_limits<int>::max())
            return wrong("an integer");
        at<int>(f, o) = int(v.get<std::int64_t>());
        return {};
    case Kind::Text:
        if (!v.is_string())
            return wrong("a string");
        at<std::string>(f, o) = v.get<std::string>();
        return {};
    case Kind::Vec3:
        if (!v.is_array() || v.size() != 3 || !numberOk(v[0]) || !numberOk(v[1]) || !numberOk(v[2]))
            return wrong("an array of three numbers");
        at<std::string>(f, o) = number(v[0].get<double>()) + "," + number(v[1].get<double>()) + "," +
                                number(v[2].get<double>());
        return {};
    case Kind::Size:
        if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer() ||
            v[0].get<std::int64_t>() < 1 || v[1].get<std::int64_t>() < 1 || v[0].get<std::int64_t>() > 1 << 20 ||
            v[1].get<std::int64_t>() > 1 << 20)
            return wrong("an array of two positive integers [width, height]");
        at<std::string>(f, o) = std::to_string(v[0].get<std::int64_t>()) + "x" + std::to_string(v[1].get<std::int64_t>());
        return {};
    case Kind::Path: {
        if (!v.is_string() || v.get<std::string>().empty())
            return wrong("a file name");
        const fs::path p(v.get<std::string>());
        at<std::string>(f, o) = (p.is_absolute() ? p : dir / p).lexically_normal().string();
        return {};
    }
    case Kind::Tf:
        if (v.is_array()) {
            at<std::string>(f, o) = v.dump();
            return {};
        }
        if (!v.is_string() || v.get<std::string>().empty())
            return wrong("an array [[value, r, g, b, a], ...] or a file name");
        {
            const fs::path p(v.get<std::string>());
            at<std::string>(f, o) = (p.is_absolute() ? p : dir / p).lexically_normal().string();
        }
        return {};
    case Kind::Box: {
        if (!v.is_array() || v.size() != 6)
            return wrong("an array of six numbers [xmin, ymin, zmin, xmax, ymax, zmax]");
        std::string text;
        for (const json& x : v) {
            if (!numberOk(x))
                return wrong("an array of six numbers [xmin, ymin, zmin, xmax, ymax, zmax]");
            text += (text.empty() ? "" : ",") + number(x.get<double>());
        }
        at<std::string>(f, o) = text;
        return {};
    }
    case Kind::Planes: {
        if (!v.is_array())
            return wrong("an array of planes [[a, b, c, d], ...]");
        std::string text;
        for (const json& pl : v) {
            if (!pl.is_array() || pl.size() != 4 || !numberOk(pl[0]) || !numberOk(pl[1]) || !numberOk(pl[2]) ||
                !numberOk(pl[3]))
                return wrong("an array of planes [[a, b, c, d], ...]");
            text += std::string(text.empty() ? "" : ";") + number(pl[0].get<double>()) + "," + number(pl[1].get<double>()) +
                    "," + number(pl[2].get<double>()) + "," + number(pl[3].get<double>());
        }
        at<std::string>(f, o) = text;
        return {};
    }
    case Kind::Seed:
        if (v.is_null()) {
            at<std::string>(f, o).clear();
            return {};
        }
        if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<std::uint64_t>() > 0xFFFFFFFFull) ||
            v.get<std::int64_t>() < 0 || v.get<std::int64_t>() > 0xFFFFFFFFll)
            return wrong("null or an integer seed in 0..4294967295");
        at<std::string>(f, o) = std::to_string(v.get<std::int64_t>());
        return {};
    }
    return {};
}

// Every member of `obj` (at JSON path `prefix`) is a field or an object holding fields.
Result<void> readObject(const json& obj, const std::string& prefix, const fs::path& dir, RenderOptions& o)
{
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
        if (const Field* f = fieldForKey(key)) {
            if (auto r = readField(*f, it.value(), dir, o); !r)
                return r;
        } else if (isPrefixOfAField(key)) {
            if (!it.value().is_object())
                return fail("key '" + key + "' must be an object");
            if (auto r = readObject(it.value(), key, dir, o); !r)
                return r;
        } else {
            return fail("unknown key '" + key + "'");
        }
    }
    return {};
}

Result<void> applySceneFile(const std::string& path, RenderOptions& o)
{
    std::error_code ec;
    if (fs::is_directory(path, ec))
        return fail(path + ": is a directory, not a scene file");
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return fail(path + ": cannot open scene file");
    std::stringstream ss;
    ss << in.rdbuf();
    if (in.bad())
        return fail(path + ": cannot read scene file");
    return applyScene(ss.str(), path, o);
}

void setPath(json& root, const std::string& key, json value)
{
    json* node = &root;
    std::size_t start = 0;
    for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', start)) {
        node = &(*node)[key.substr(start, dot - start)];
        start = dot + 1;
    }
    (*node)[key.substr(start)] = std::move(value);
}

Result<Shading> shadingOf(const RenderOptions& o)
{
    Shading s = o.light;
    if (o.shading == "none")
        s.enabled = false;
    else if (o.shading == "phong")
        s.enabled = true;
    else
        return fail("shading must be none or phong, got '" + o.shading + "'");
    const auto g = gradientsFromName(o.gradients);
    if (!g)
        return fail("gradients must be reconstruction or lattice, got '" + o.gradients + "'");
    s.gradients = *g;
    return s;
}

} // namespace

Result<TransferFunction> loadTf(const std::string& tf)
{
    if (tf.empty())
        return TransferFunction::defaultPreset();
    const std::size_t first = tf.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && tf[first] == '[') {
        auto t = TransferFunction::fromJson(tf);
        if (!t)
            return fail(t.failure(), "transfer_function");
        return t;
    }
    return TransferFunction::load(tf);
}

Result<void> applyScene(const std::string& text, const std::string& path, RenderOptions& o)
{
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded())
        return fail(path + ": not valid JSON");
    if (!j.is_object())
        return fail(path + ": a scene must be a JSON object");
    const fs::path dir = fs::path(path).parent_path();
    if (auto r = readObject(j, "", dir, o); !r)
        return fail(r.failure(), path);
    // The same contradictions the command line refuses.
    const json* cam = j.contains("camera") ? &j["camera"] : nullptr;
    if (cam && cam->contains("eye") && (cam->contains("azimuth") || cam->contains("elevation") || cam->contains("distance")))
        return fail(path + ": camera.eye excludes camera.azimuth, elevation and distance (a look-at camera or an orbit)");
    if (cam && !cam->contains("eye") && (cam->contains("center") || cam->contains("up")))
        return fail(path + ": camera.center and camera.up need camera.eye");
    const json* vol = j.contains("volume") ? &j["volume"] : nullptr;
    if (vol && vol->contains("file") && (vol->contains("synth") || vol->contains("res")))
        return fail(path + ": volume.file excludes volume.synth and volume.res");
    if (vol && vol->contains("raw") && !vol->contains("file"))
        return fail(path + ": volume.raw needs volume.file");
    return {};
}

void addRenderFlags(CLI::App& cmd, RenderOptions& o)
{
    o.volume.add(cmd);
    o.backend.add(cmd);
    cmd.add_option("--scene", o.scene, "Scene file (JSON) with the render's options; flags given here override it");
    cmd.add_option("--save-scene", o.saveScene, "Write the effective scene (JSON) to this file");
    cmd.add_option("--size", o.size, "Image size WIDTHxHEIGHT")->capture_default_str();
    cmd.add_option("--step", o.step, "Sampling step in equivalent CC voxels")->capture_default_str();
    cmd.add_option("--azimuth", o.orbit.azimuthDeg, "Orbit azimuth in degrees (from +x towards +y)")->capture_default_str();
    cmd.add_option("--elevation", o.orbit.elevationDeg, "Orbit elevation in degrees (towards +z)")->capture_default_str();
    cmd.add_option("--distance", o.orbit.distance, "Orbit distance in bounding radii")->capture_default_str();
    cmd.add_option("--fov", o.orbit.fovDeg, "Vertical field of view in degrees")->capture_default_str();
    cmd.add_option("--eye", o.eye, "Explicit camera position x,y,z (instead of the orbit)");
    cmd.add_option("--center", o.center, "Point looked at x,y,z (with --eye; default: volume centre)");
    cmd.add_option("--up", o.up, "Up vector x,y,z (with --eye; default 0,0,1)");
    cmd.add_option("--tf", o.tf, "Transfer function JSON file [[value,r,g,b,a],...] (default: ML preset)");
    cmd.add_option("--shading", o.shading, "Shading: phong (Blinn-Phong, headlight) or none")
        ->check(CLI::IsMember({"none", "phong"}))
        ->capture_default_str();
    cmd.add_option("--gradients", o.gradients,
                   "Shading normals: reconstruction (central differences of the scheme) or lattice (a gradient "
                   "per sample, reconstructed by the scheme: faster, 4 bytes per sample)")
        ->check(CLI::IsMember({"reconstruction", "lattice"}))
        ->capture_default_str();
    cmd.add_option("--ambient", o.light.ambient, "Phong ambient coefficient")->capture_default_str();
    cmd.add_option("--diffuse", o.light.diffuse, "Phong diffuse coefficient")->capture_default_str();
    cmd.add_option("--specular", o.light.specular, "Phong specular coefficient")->capture_default_str();
    cmd.add_option("--shininess", o.light.shininess, "Phong specular exponent (integer 1..1024)")->capture_default_str();
    cmd.add_option("--classification", o.classification,
                   "post: interpolate, then classify; pre: classify the lattice samples, then interpolate colour and opacity")
        ->check(CLI::IsMember({"post", "pre"}))
        ->capture_default_str();
    cmd.add_option("--mode", o.mode, "dvr (compositing), mip (maximum intensity) or iso (first isosurface hit)")
        ->check(CLI::IsMember({"dvr", "mip", "iso"}))
        ->capture_default_str();
    cmd.add_option("--iso", o.iso, "Isovalue (--mode iso)")->capture_default_str();
    cmd.add_option("--iso-color", o.isoColor, "Surface colour r,g,b in [0,1] (--mode iso)")->capture_default_str();
    cmd.add_option("--ert", o.ert, "Early ray termination opacity (1 disables)")->capture_default_str();
    cmd.add_option("--background", o.background, "Background colour r,g,b in [0,1]")->capture_default_str();
    cmd.add_option("-o,--output", o.output, "Output PNG")->capture_default_str();
    o.shear.add(cmd);
    cmd.add_option("--adaptive", o.adaptive,
                   "Adaptive depth sampling: bisect where consecutive samples differ by more than this (0: off)")
        ->capture_default_str();
    cmd.add_option("--adaptive-depth", o.adaptiveDepth, "Most bisections per sample interval")->capture_default_str();
    cmd.add_option("--jitter", o.jitter,
                   "Jitter each ray's start by a per-pixel pseudo-random fraction of the step, from this seed, or off (default: off)");
    cmd.add_option("--clip-box", o.clipBox,
                   "Clip box xmin,ymin,zmin,xmax,ymax,zmax (world): only samples inside it are taken");
    cmd.add_option("--clip-planes", o.clipPlanes,
                   "Clip planes a,b,c,d;a,b,c,d;... (at most 6): only samples where a x + b y + c z + d >= 0 are taken");
    cmd.add_flag("--stats", o.stats, "Print one JSON line of statistics on stdout (rays, samples, macrocells leapt, times)");
    cmd.add_flag("--no-skip", o.noSkip, "Do not leap over empty space (the image is the same; for comparison)");
    cmd.add_option("--repeat", o.repeat, "Timed renders after the warm-up; --stats reports their median, min, max")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
}

Result<RenderOptions> effectiveOptions(const CLI::App& cmd, const RenderOptions& cli)
{
    if (cmd.count("--eye") && (cmd.count("--azimuth") || cmd.count("--elevation") || cmd.count("--distance")))
        return fail("--eye excludes --azimuth, --elevation and --distance (a look-at camera or an orbit)");
    RenderOptions o;
    if (!cli.scene.empty())
        if (auto r = applySceneFile(cli.scene, o); !r)
            return r.failure();
    // The command line wins. A camera or volume given there replaces the scene's of the other kind.
    if (cmd.count("--azimuth") || cmd.count("--elevation") || cmd.count("--distance"))
        o.eye.clear(), o.center.clear(), o.up.clear();
    if (cmd.count("--eye"))
        o.center.clear(), o.up.clear();
    if (cmd.count("--res") && !cmd.count("--synth") && !o.volume.file.empty() && !cmd.count("--volume"))
        return fail("--res applies to the synthetic volume, and the scene names a file (add --synth ml to replace it)");
    const VolumeOptions defaults;
    if (cmd.count("--synth") || cmd.count("--volume")) {
        o.volume.file.clear();
        o.volume.rawDims = defaults.rawDims;
        o.volume.rawType = defaults.rawType;
        o.volume.rawEndian = defaults.rawEndian;
        o.volume.rawSpacing = defaults.rawSpacing;
    }
    // Another grid on the command line takes that grid's default scheme unless --interp says.
    if (cmd.count("--grid") && !cmd.count("--interp"))
        o.volume.interp.clear();
    for (const Field& f : kFields)
        if (cmd.count(f.flag))
            copyField(f, cli, o);
    o.backend = cli.backend;
    o.scene = cli.scene;
    o.saveScene = cli.saveScene;
    o.output = cli.output;
    o.stats = cli.stats;
    o.repeat = cli.repeat;
    o.noSkip = cli.noSkip;
    if (o.eye.empty() && (!o.center.empty() || !o.up.empty()))
        return fail("camera centre and up need a camera eye (--eye or camera.eye)");
    return o;
}

Result<RenderSettings> renderSettings(const RenderOptions& o, const Volume& vol)
{
    auto size = parseSize("size", o.size);
    if (!size)
        return size.failure();
    auto bg = parseVec3("background", o.background);
    if (!bg)
        return bg.failure();
    auto isoColor = parseVec3("iso colour", o.isoColor);
    if (!isoColor)
        return isoColor.failure();
    auto mode = modeFromName(o.mode);
    if (!mode)
        return fail("mode must be dvr, mip or iso, got '" + o.mode + "'");
    auto shading = shadingOf(o);
    if (!shading)
        return shading.failure();
    if (o.classification != "post" && o.classification != "pre")
        return fail("classification must be post or pre, got '" + o.classification + "'");
    std::optional<std::uint32_t> seed;
    if (!o.jitter.empty() && o.jitter != "off") {
        std::uint32_t v = 0;
        const char* e = o.jitter.data() + o.jitter.size();
        auto r = std::from_chars(o.jitter.data(), e, v);
        if (r.ec != std::errc() || r.ptr != e)
            return fail("jitter seed must be an integer in 0..4294967295 (or off), got '" + o.jitter + "'");
        seed = v;
    }
    if (!o.shear.axis.empty() && (o.shear.axis.size() != 1 || o.shear.axis[0] < 'x' || o.shear.axis[0] > 'z'))
        return fail("shear axis must be x, y or z, got '" + o.shear.axis + "'");
    if (!o.shear.sign.empty() && (o.shear.sign.size() != 2 || (o.shear.sign[0] != '+' && o.shear.sign[0] != '-') ||
                                  (o.shear.sign[1] != '+' && o.shear.sign[1] != '-')))
        return fail("shear sign must be ++, +-, -+ or --, got '" + o.shear.sign + "'");

    RenderSettings rs;
    if (!o.clipBox.empty()) {
        auto b = parseBox("clip box", o.clipBox);
        if (!b)
            return b.failure();
        rs.clipBox = *b;
    }
    auto planes = parsePlanes("clip planes", o.clipPlanes);
    if (!planes)
        return planes.failure();
    rs.clipPlanes = *planes;
    rs.width = size->x;
    rs.height = size->y;
    rs.step = o.step;
    rs.ert = o.ert;
    rs.background = *bg;
    rs.adaptiveThreshold = o.adaptive;
    rs.adaptiveDepth = o.adaptiveDepth;
    o.shear.apply(rs);
    rs.mode = *mode;
    rs.shading = *shading;
    rs.preclassify = o.classification == "pre";
    rs.isoValue = o.iso;
    rs.isoColor = *isoColor;
    rs.jitterSeed = seed;
    rs.skipEmpty = !o.noSkip;
    if (!o.eye.empty()) {
        auto eye = parseVec3("eye", o.eye);
        if (!eye)
            return eye.failure();
        rs.camera.eye = *eye;
        rs.camera.center = vol.boxCenter();
        rs.camera.up = glm::dvec3(0.0, 0.0, 1.0);
        if (!o.center.empty()) {
            auto c = parseVec3("center", o.center);
            if (!c)
                return c.failure();
            rs.camera.center = *c;
        }
        if (!o.up.empty()) {
            auto u = parseVec3("up", o.up);
            if (!u)
                return u.failure();
            rs.camera.up = *u;
        }
        rs.camera.fovDeg = o.orbit.fovDeg;
    } else {
        if (!(o.orbit.distance > 0.0) || !std::isfinite(o.orbit.distance))
            return fail("camera distance must be a positive number");
        if (!std::isfinite(o.orbit.azimuthDeg) || !std::isfinite(o.orbit.elevationDeg))
            return fail("camera azimuth and elevation must be finite");
        rs.camera = orbitCamera(vol, o.orbit);
    }
    return rs;
}

Result<RenderJob> prepareJob(const RenderOptions& o)
{
    // What can be checked without reading anything comes first (the settings, on an empty
    // volume: the camera's volume-relative parts are recomputed below).
    if (auto c = o.volume.check(); !c)
        return c.failure();
    if (auto c = renderSettings(o, Volume()); !c)
        return c.failure();
    auto tf = loadTf(o.tf);
    if (!tf)
        return tf.failure();

    RenderJob job;
    auto vol = o.volume.load(&job.note);
    if (!vol)
        return vol.failure();
    job.volume = std::move(*vol);
    auto scheme = o.volume.scheme(job.volume.lattice.grid);
    if (!scheme)
        return scheme.failure();
    job.scheme = *scheme;
    if (schemeNeedsPrefilter(job.scheme)) { // the coefficient volume, for both backends alike
        auto coef = prefilterFor(job.volume, job.scheme);
        if (!coef)
            return coef.failure();
        job.volume = std::move(*coef);
    }
    job.tf = std::move(*tf);
    auto rs = renderSettings(o, job.volume);
    if (!rs)
        return rs.failure();
    job.settings = *rs;
    return job;
}

Result<nlohmann::json> sceneJson(const RenderOptions& o, const TransferFunction& tf)
{
    json j = json::object();
    for (const Field& f : kFields) {
        const std::string key = f.key;
        // Only what is in effect: the volume's own kind of source, the camera's own kind.
        const bool fromFile = !o.volume.file.empty();
        if ((key == "volume.synth" || key == "volume.res") && fromFile)
            continue;
        if (key.rfind("volume.raw.", 0) == 0 && (!fromFile || o.volume.rawDims.empty()))
            continue;
        const bool lookAt = !o.eye.empty();
        if ((key == "camera.azimuth" || key == "camera.elevation" || key == "camera.distance") && lookAt)
            continue;
        switch (f.kind) {
        case Kind::Number: setPath(j, key, at<double>(f, o)); break;
        case Kind::Integer: setPath(j, key, at<int>(f, o)); break;
        case Kind::Text:
            if (!at<std::string>(f, o).empty())
                setPath(j, key, at<std::string>(f, o));
            break;
        case Kind::Vec3: {
            const std::string& s = at<std::string>(f, o);
            if (s.empty())
                break;
            auto v = parseVec3(key, s);
            if (!v)
                return v.failure();
            setPath(j, key, json::array({v->x, v->y, v->z}));
            break;
        }
        case Kind::Size: {
            auto v = parseSize(key, at<std::string>(f, o));
            if (!v)
                return v.failure();
            setPath(j, key, json::array({v->x, v->y}));
            break;
        }
        case Kind::Path:
            if (!at<std::string>(f, o).empty())
                setPath(j, key, fs::absolute(at<std::string>(f, o)).lexically_normal().string());
            break;
        case Kind::Tf: {
            json points = json::array();
            for (const TfPoint& p : tf.points)
                points.push_back({p.value, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
            setPath(j, key, points);
            break;
        }
        case Kind::Box: {
            const std::string& s = at<std::string>(f, o);
            if (s.empty())
                break;
            auto b = parseBox(key, s);
            if (!b)
                return b.failure();
            setPath(j, key, json::array({b->first.x, b->first.y, b->first.z, b->second.x, b->second.y, b->second.z}));
            break;
        }
        case Kind::Planes: {
            const std::string& s = at<std::string>(f, o);
            if (s.empty())
                break;
            auto planes = parsePlanes(key, s);
            if (!planes)
                return planes.failure();
            json a = json::array();
            for (const glm::dvec4& pl : *planes)
                a.push_back(json::array({pl.x, pl.y, pl.z, pl.w}));
            setPath(j, key, a);
            break;
        }
        case Kind::Seed: {
            const std::string& s = at<std::string>(f, o);
            setPath(j, key, s.empty() || s == "off" ? json(nullptr) : json(std::stoll(s)));
            break;
        }
        }
    }
    return j;
}

} // namespace bccray::cli
