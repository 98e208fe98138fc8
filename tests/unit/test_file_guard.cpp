// Nothing lost (issue 18): RunFiles refuses an output that is an input (same path, alias,
// symbolic link, hard link) or another output (numbered --every names included) and any output
// that is not a regular file; inputs that are not files are refused before they are opened; the
// atomic writer never writes through a link nor renames over a special file; a scene nested
// 100 000 deep is refused in a linear pass.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/OutputFile.h"
#include "gisfluid/io/SceneJson.h"

namespace fs = std::filesystem;
using namespace gisfluid;
using namespace gisfluid::io;

namespace {

class TempDir {
public:
    TempDir() {
        std::random_device rd;
        path_ = fs::temp_directory_path() / ("gisfluid_guard_" + std::to_string(rd()) + "_" + std::to_string(rd()));
        fs::create_directories(path_ / "sub");
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    std::string file(const std::string& name) const { return (path_ / name).string(); }
    std::string write(const std::string& name, const std::string& text) const {
        std::ofstream(file(name), std::ios::binary) << text;
        return file(name);
    }
    bool anyPartial() const {
        for (const auto& e : fs::recursive_directory_iterator(path_))
            if (e.path().string().find(".partial") != std::string::npos) return true;
        return false;
    }

private:
    fs::path path_;
};

/// The InputError message of f(), or "" when it did not throw.
template <class F>
std::string errorOf(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(RunFiles, AnOutputOnAnInputIsRefusedBySamePathAliasSymlinkAndHardLink) {
    TempDir d;
    const std::string dem = d.write("dem.tif", "not really a DEM, but a file");
    fs::create_symlink("dem.tif", d.file("link.tif"));
    fs::create_hard_link(dem, d.file("hard.tif"));
    for (const std::string& out : {dem, d.file("sub/../dem.tif"), d.file("./dem.tif"), d.file("link.tif"),
                                   d.file("hard.tif")}) {
        RunFiles f;
        f.addInput("terrain.dem", dem);
        f.addOutput("--max-depth", out, {".tif", ".tiff"});
        const std::string msg = errorOf([&] { f.check(); });
        EXPECT_TRUE(has(msg, "--max-depth " + out) && has(msg, "terrain.dem") && has(msg, "never replaces an input"))
            << out << ": " << msg;
    }
    // a new file beside it is fine
    RunFiles ok;
    ok.addInput("terrain.dem", dem);
    ok.addOutput("--max-depth", d.file("depth.tif"), {".tif"});
    EXPECT_EQ(errorOf([&] { ok.check(); }), "");
    EXPECT_FALSE(fs::exists(d.file("depth.tif")));
}

TEST(RunFiles, TwoOutputsOnOneFileAreRefusedAliasesIncluded) {
    TempDir d;
    RunFiles f;
    f.addOutput("--max-depth", d.file("sub/a.tif"), {".tif"});
    f.addOutput("--arrival", d.file("./sub/../sub/a.tif"), {".tif"});
    const std::string msg = errorOf([&] { f.check(); });
    EXPECT_TRUE(has(msg, "--arrival") && has(msg, "--max-depth") && has(msg, "same file")) << msg;
}

TEST(RunFiles, NumberedEveryNamesClashWithOtherOutputsAndInputs) {
    TempDir d;
    RunFiles f;
    f.addOutput("--export-particles", d.file("p.ply"), {".vtk", ".ply"}, 5);
    f.addOutput("--export-mesh", d.file("p_000010.ply"), {".obj", ".ply"});
    const std::string msg = errorOf([&] { f.check(); });
    EXPECT_TRUE(has(msg, "--every 5") && has(msg, "--export-mesh")) << msg;

    const std::string in = d.write("q_000003.vtk", "an input someone named like an export");
    RunFiles g;
    g.addInput("the scene", in);
    g.addOutput("--export-particles", d.file("q.vtk"), {".vtk"}, 3);
    EXPECT_TRUE(has(errorOf([&] { g.check(); }), "the scene"));
    // without --every the numbered names are not written: no clash
    RunFiles h;
    h.addInput("the scene", in);
    h.addOutput("--export-particles", d.file("q.vtk"), {".vtk"}, 0);
    EXPECT_EQ(errorOf([&] { h.check(); }), "");
    // nor is a name of another stem one of them
    RunFiles k;
    k.addOutput("--export-particles", d.file("q.vtk"), {".vtk"}, 3);
    k.addOutput("--export-mesh", d.file("qq_000003.vtk"), {});
    EXPECT_EQ(errorOf([&] { k.check(); }), "");
}

TEST(RunFiles, SpecialFilesEmptyPathsAndWrongExtensionsAreRefused) {
    TempDir d;
    ASSERT_EQ(::mkfifo(d.file("fifo.csv").c_str(), 0644), 0);
    fs::create_directories(d.file("folder.json"));
    auto refused = [&](const std::string& option, const std::string& path, std::vector<std::string> ext,
                       std::initializer_list<std::string> words) {
        RunFiles f;
        f.addOutput(option, path, std::move(ext));
        const std::string msg = errorOf([&] { f.check(); });
        for (const std::string& w : words) EXPECT_TRUE(has(msg, w)) << path << ": " << msg << " (wanted " << w << ")";
    };
    refused("--timeseries", d.file("fifo.csv"), {".csv"}, {"fifo.csv", "FIFO"});
    refused("--stats", d.file("folder.json"), {".json"}, {"folder.json", "folder"});
    refused("--stats", "", {".json"}, {"--stats", "empty"});
    refused("--stats", d.file("s.tif"), {".json"}, {"--stats", ".json"});
    refused("--screenshot", d.file("s.jpg"), {".png"}, {"--screenshot", ".png"});
    refused("--stats", d.file("missing/s.json"), {".json"}, {"does not exist"});
    refused("--screenshot", "/proc/gisfluid_x.png", {".png"}, {"/proc/gisfluid_x.png", "cannot write"});
    // a device node (made here, never a real /dev path): refused, and still a device after
    const std::string dev = d.file("full.json");
    ASSERT_EQ(::mknod(dev.c_str(), S_IFCHR | 0600, makedev(1, 7)), 0) << "mknod needs root (CI runs as root)";
    refused("--stats", dev, {".json"}, {"full.json", "character device"});
    struct stat st;
    ASSERT_EQ(::stat(dev.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST(InputFiles, AFifoADeviceAndAFolderAreRefusedBeforeOpening) {
    TempDir d;
    ASSERT_EQ(::mkfifo(d.file("dem.tif").c_str(), 0644), 0);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_TRUE(has(errorOf([&] { checkInputFile("DEM", d.file("dem.tif")); }), "FIFO"));
    EXPECT_TRUE(has(errorOf([&] { readTextInput("scene", d.file("dem.tif"), 1000); }), "FIFO"));
    ASSERT_EQ(::mknod(d.file("zero.csv").c_str(), S_IFCHR | 0600, makedev(1, 5)), 0);
    EXPECT_TRUE(has(errorOf([&] { readTextInput("hydrograph", d.file("zero.csv"), 1000); }), "character device"));
    EXPECT_TRUE(has(errorOf([&] { readTextInput("hydrograph", d.file("sub"), 1000); }), "folder"));
    // no wait: a FIFO opened for reading would block until a writer came
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
    // a missing file is the reader's to name
    EXPECT_EQ(errorOf([&] { checkInputFile("DEM", d.file("none.tif")); }), "");
    EXPECT_TRUE(has(errorOf([&] { readTextInput("scene", d.file("none.json"), 1000); }), "No such file"));
}

TEST(InputFiles, TextInputsHaveASizeLimit) {
    TempDir d;
    const std::string big = d.write("big.csv", std::string(2048, 'x'));
    EXPECT_TRUE(has(errorOf([&] { readTextInput("hydrograph", big, 1024); }), "1 KiB"));
    EXPECT_EQ(readTextInput("hydrograph", big, 4096).size(), 2048u);
}

TEST(InputFiles, ADeeplyNestedSceneIsRefusedInMilliseconds) {
    TempDir d;
    const std::string path =
        d.write("deep.json", "{\"terrain\":" + std::string(100000, '[') + std::string(100000, ']') + "}");
    const auto t0 = std::chrono::steady_clock::now();
    const std::string msg = errorOf([&] { loadScene(path); });
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(has(msg, "deep.json") && has(msg, "nested deeper than")) << msg;
    EXPECT_LT(s, 1.0);  // a linear pass: ~1 ms here; the parse it replaces took minutes
    // brackets inside strings and comments do not count
    const std::string ok = d.write("ok.json", "{\"description\": \"" + std::string(100, '[') +
                                                  "\" /* [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[ */,"
                                                  " \"box\": {\"min\": [0,0,0], \"max\": [1,1,1]}}");
    EXPECT_FALSE(has(errorOf([&] { loadScene(ok); }), "nested"));
}

TEST(AtomicWrite, NeverWritesThroughALinkNorRenamesOverASpecialFile) {
    TempDir d;
    const std::string victim = d.write("victim.txt", "precious");
    // a stale "<out>.partial" that is a link to another file: removed, never written through
    fs::create_symlink("victim.txt", d.file("out.json.partial"));
    writeFileAtomically(d.file("out.json"), "{}\n");
    std::ifstream in(victim);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text, "precious");
    EXPECT_TRUE(fs::exists(d.file("out.json")));
    EXPECT_FALSE(d.anyPartial());
    // a FIFO as the target: refused at the rename, the FIFO kept, no partial left
    ASSERT_EQ(::mkfifo(d.file("pipe.json").c_str(), 0644), 0);
    EXPECT_TRUE(has(errorOf([&] { writeFileAtomically(d.file("pipe.json"), "{}"); }), "not a regular file"));
    EXPECT_TRUE(fs::is_fifo(d.file("pipe.json")));
    EXPECT_FALSE(d.anyPartial());
}

TEST(PartialFiles, TheRegistryRemovesWhatIsBeingWritten) {
    TempDir d;
    const std::string partial = d.write("x.tif.partial", "half");
    {
        PartialFileRegistration reg(partial);
        removePartialFilesNow();  // what the second Ctrl-C does
        EXPECT_FALSE(fs::exists(partial));
    }
    // once unregistered (written and renamed), a file of that name is left alone
    d.write("x.tif.partial", "someone else's");
    removePartialFilesNow();
    EXPECT_TRUE(fs::exists(partial));
}

// --record DIR: a folder (existing or creatable), never a file, never the folder of an input,
// and its numbered frame names are no other output's.
TEST(RunFiles, ARecordFolderIsAFolderOfItsOwn) {
    TempDir d;
    const std::string dem = d.write("dem.tif", "x");
    auto check = [&](const std::string& dir, const std::string& otherOutput = "") {
        return errorOf([&] {
            RunFiles f;
            f.addInput("terrain.dem", dem);
            if (!otherOutput.empty()) f.addOutput("--screenshot", otherOutput, {".png"});
            f.addOutputFolder("--record", dir, "frame", ".png");
            f.check();
        });
    };
    EXPECT_EQ(check(d.file("sub")), "");             // exists
    EXPECT_EQ(check(d.file("sub/new")), "");         // creatable
    EXPECT_FALSE(fs::exists(d.file("sub/new")));     // check() creates nothing
    EXPECT_NE(check(d.file("dem.tif")).find("not a folder"), std::string::npos);
    EXPECT_NE(check(d.file("")).find("holds the input terrain.dem"), std::string::npos);
    EXPECT_NE(check(d.file("sub/../")).find("holds the input"), std::string::npos);  // an alias
    EXPECT_NE(check(d.file("no/such/x")).find("cannot be created"), std::string::npos);
    EXPECT_NE(check(d.file("sub"), d.file("sub/frame_000007.png")).find("one of its frames"), std::string::npos);
    EXPECT_EQ(check(d.file("sub"), d.file("sub/frame.png")), "");  // not a numbered name
    EXPECT_NE(check("").find("empty"), std::string::npos);
}
