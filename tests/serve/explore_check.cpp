// A real browser against a real `tvvr explore`: Debian's Chromium, headless, loads the explore
// page and is driven through the DevTools protocol as a user would: it presses play (the shown
// step must advance through the series, in order, from frames pushed by the server), drags the
// frame with the mouse (the view's azimuth and elevation must follow the drag, and a frame of the
// dragged view must come back), turns the wheel (the zoom must change), picks a preset from the
// menu (a frame with that map must come back) and presses "keep this view" (the camera path must
// then hold that view). Last, the pixels the page shows (read from a canvas the image is drawn
// into) must equal those of GET /api/view for the same view. Exit 77 (meson: skipped) when no
// Chromium is installed.
//
//   explore_check [SCREENSHOT.png]   (TVVR_BUILD_DIR: where tvvr is)
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "client.hpp"
#include "devtools.hpp"
#include "output/frame.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace tvvr::test::devtools;
using clock_type = std::chrono::steady_clock;

namespace {

const check c{"explore_check"};
bool late() { return c.late(); }
int fail(const std::string& why) { return c.fail(why); }

// What the page shows: the frame's number of frames shown, the view it shows (from the push's
// header), its decoded size, and the controls' state.
const char* probe = R"JS(JSON.stringify((() => {
  const img = document.getElementById('frame');
  return { frames: Number(img.dataset.frames), step: Number(img.dataset.step), ticket: Number(img.dataset.ticket),
           azimuth: Number(img.dataset.azimuth || 'NaN'), tf: img.dataset.tf || '', width: img.naturalWidth,
           height: img.naturalHeight, complete: img.complete, state: document.getElementById('state').textContent,
           time: document.getElementById('time').textContent, keyframes: Number(document.body.dataset.keyframes || '0'),
           playing: document.body.dataset.playing === '1' };
})()))JS";

// The sum of the R, G and B bytes of the shown frame, drawn into a canvas (the pixels the user sees).
const char* pixel_sum = R"JS(JSON.stringify((() => {
  const img = document.getElementById('frame');
  const c = document.createElement('canvas');
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const g = c.getContext('2d');
  g.drawImage(img, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let s = 0;
  for (let i = 0; i < d.length; i += 4) s += d[i] + d[i + 1] + d[i + 2];
  return { sum: s, ticket: Number(img.dataset.ticket) };
})()))JS";

const char* frame_centre = R"JS(JSON.stringify((() => {
  const r = document.getElementById('frame').getBoundingClientRect();
  return { x: r.left + r.width / 2, y: r.top + r.height / 2 };
})()))JS";

}  // namespace

int main(int argc, char** argv) {
    const std::string chromium = find_chromium();
    if (chromium.empty()) {
        std::printf("explore_check: SKIP: no chromium on PATH (./run.sh installs Debian's chromium)\n");
        return 77;
    }
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const std::string tvvr = tvvr_binary();
    tvvr::test::temp_dir tmp;
    ::setenv("XDG_CACHE_HOME", (tmp / "cache").c_str(), 1);

    const int steps = 12;
    if (const std::string why = run_to_end({tvvr, "synth", "-o", (tmp / "series").string(), "--steps", std::to_string(steps),
                                            "--size", "48", "--type", "f32"},
                                           tmp / "synth.log");
        !why.empty())
        return fail(why);
    children kids;
    std::string why;
    const std::string url = start_serving({tvvr, "explore", (tmp / "series").string(), "-P", "2", "--image", "320x240", "--serve",
                                           "127.0.0.1:0"},
                                          tmp / "explore.log", c, kids, why);
    if (url.empty()) return fail(why);
    const pid_t run = kids.server;
    const std::uint16_t port = static_cast<std::uint16_t>(std::stoi(url.substr(url.rfind(':') + 1)));

    const browser b = start_chromium(chromium, url, tmp.path(), c.deadline);
    kids.browser = b.pid;
    if (!b.why.empty()) return fail(b.why);
    int status = 0;

    try {
        tvvr::test::ws_client ws(b.devtools_port, b.page_path);
        if (ws.status() != 101) return fail("DevTools WebSocket answered " + std::to_string(ws.status()));
        int id = 0;
        auto look = [&] { return evaluate(ws, ++id, probe); };
        auto click = [&](const std::string& button) {
            (void)evaluate(ws, ++id, "document.getElementById('" + button + "').click(), 'null'");
        };
        // Polls the page until `done` holds for what it shows, or the deadline.
        auto wait_until = [&](const auto& done, const char* what) {
            nlohmann::json v;
            while (!late()) {
                v = look();
                if (v.is_object() && done(v)) return v;
                std::this_thread::sleep_for(50ms);  // polling the page
            }
            throw std::runtime_error(std::string("timed out waiting for ") + what + "; the page shows " + v.dump());
        };

        // 1. The first view arrives by itself.
        auto v = wait_until([](const auto& s) { return s["frames"].template get<int>() >= 1 && s["width"] == 320 && s["height"] == 240; },
                            "the first frame");
        std::printf("explore_check: first frame: %s\n", v.dump().c_str());

        // 2. Play: the shown step advances through the series one after the other and loops.
        // Every step the frame shows is recorded by an observer of its data-step attribute (the
        // test's own script: polling would miss steps that go by faster than it looks).
        (void)evaluate(ws, ++id, "window.shown = []; new MutationObserver(() => window.shown.push("
                                 "Number(document.getElementById('frame').dataset.step))).observe("
                                 "document.getElementById('frame'), {attributes: true, attributeFilter: ['data-step']}); 'null'");
        click("play");
        std::vector<int> shown;
        while (!late()) {
            shown.clear();
            for (const auto& x : evaluate(ws, ++id, "JSON.stringify(window.shown)"))
                if (shown.empty() || shown.back() != x.get<int>()) shown.push_back(x.get<int>());
            if (shown.size() >= static_cast<std::size_t>(steps) + 4) break;
            std::this_thread::sleep_for(50ms);  // polling the page
        }
        click("play");  // pause
        if (shown.size() < static_cast<std::size_t>(steps) + 4)
            return fail("play showed too few steps: " + nlohmann::json(shown).dump());
        for (std::size_t i = 1; i < shown.size(); ++i)
            if (shown[i] != (shown[i - 1] + 1) % steps)
                return fail("play did not show the steps one after the other, looping: " + nlohmann::json(shown).dump());
        std::printf("explore_check: play showed steps %s\n", nlohmann::json(shown).dump().c_str());
        v = wait_until([](const auto& s) { return !s["playing"].template get<bool>(); }, "pause");
        std::this_thread::sleep_for(300ms);  // the frame of the last step asked for before the pause
        const double azimuth0 = look()["azimuth"].get<double>();

        // 3. Drag to orbit: 120 px to the left in 12 moves turns the azimuth by +60 degrees.
        const auto c = evaluate(ws, ++id, frame_centre);
        const double x = c["x"].get<double>(), y = c["y"].get<double>();
        command(ws, ++id, "Input.dispatchMouseEvent", {{"type", "mousePressed"}, {"x", x}, {"y", y}, {"button", "left"}, {"buttons", 1}, {"clickCount", 1}});
        for (int i = 1; i <= 12; ++i) {
            command(ws, ++id, "Input.dispatchMouseEvent", {{"type", "mouseMoved"}, {"x", x - 10 * i}, {"y", y}, {"button", "left"}, {"buttons", 1}});
            std::this_thread::sleep_for(16ms);  // a drag's pace
        }
        command(ws, ++id, "Input.dispatchMouseEvent", {{"type", "mouseReleased"}, {"x", x - 120}, {"y", y}, {"button", "left"}, {"buttons", 0}, {"clickCount", 1}});
        v = wait_until([&](const auto& s) { return std::abs(s["azimuth"].template get<double>() - (azimuth0 + 60)) < 1e-6; },
                       "a frame of the dragged view");
        std::printf("explore_check: dragged: azimuth %g -> %g\n", azimuth0, v["azimuth"].get<double>());

        // 4. Wheel to zoom in.
        const double zoom0 = nlohmann::json::parse(tvvr::test::get(port, "/api/explore").body)["view"]["zoom"].get<double>();
        command(ws, ++id, "Input.dispatchMouseEvent", {{"type", "mouseWheel"}, {"x", x}, {"y", y}, {"deltaX", 0}, {"deltaY", -100}});
        double zoom1 = zoom0;
        for (int i = 0; i < 100 && zoom1 == zoom0 && !late(); ++i) {
            std::this_thread::sleep_for(50ms);  // polling the session
            zoom1 = nlohmann::json::parse(tvvr::test::get(port, "/api/explore").body)["view"]["zoom"].get<double>();
        }
        if (!(std::abs(zoom1 - zoom0 * 1.1) < 1e-9)) return fail("the wheel did not zoom in by 1.1: " + std::to_string(zoom1));
        std::printf("explore_check: wheel: zoom %g -> %g\n", zoom0, zoom1);

        // 5. A preset from the menu.
        (void)evaluate(ws, ++id, "(() => { const s = document.getElementById('tf'); s.value = 'hot'; "
                                 "s.dispatchEvent(new Event('change')); return 'null'; })()");
        v = wait_until([](const auto& s) { return s["tf"] == "hot"; }, "a frame with the preset picked");

        // 6. Keep this view.
        click("keep");
        v = wait_until([](const auto& s) { return s["keyframes"].template get<int>() == 1; }, "the view kept");
        const auto path = tvvr::test::get(port, "/api/camera-path");
        if (path.status != 200) return fail("GET /api/camera-path: " + std::to_string(path.status) + " " + path.body);
        const auto key = nlohmann::json::parse(path.body)["keyframes"][0];
        const auto view = nlohmann::json::parse(tvvr::test::get(port, "/api/explore").body)["view"];
        if (key["tf"] != "hot" || key["azimuth"] != view["azimuth"] || key["zoom"] != view["zoom"] || key["frame"] != view["step"])
            return fail("the kept keyframe " + key.dump() + " is not the view " + view.dump());
        std::printf("explore_check: kept %s\n", key.dump().c_str());

        if (argc > 1) {
            const auto shot = command(ws, ++id, "Page.captureScreenshot", {{"format", "png"}});
            std::ofstream(argv[1], std::ios::binary) << tvvr::test::base64_decode(shot["data"].get<std::string>());
        }

        // 7. The pixels shown are those of GET /api/view for the same view.
        std::this_thread::sleep_for(300ms);
        const auto shown_sum = evaluate(ws, ++id, pixel_sum);
        const std::string q = "/api/view?step=" + view["step"].dump() + "&azimuth=" + view["azimuth"].dump() +
                              "&elevation=" + view["elevation"].dump() + "&zoom=" + view["zoom"].dump() + "&tf=hot";
        const auto direct = tvvr::test::get(port, q);
        if (direct.status != 200) return fail("GET " + q + ": " + std::to_string(direct.status));
        std::ofstream(tmp / "direct.png", std::ios::binary) << direct.body;
        const auto px = tvvr::output::read_png(tmp / "direct.png");
        long long sum = 0;
        for (unsigned char ch : px.rgb) sum += ch;
        std::printf("explore_check: the page shows RGB sum %lld, GET /api/view of its view %lld\n", shown_sum["sum"].get<long long>(), sum);
        if (shown_sum["sum"].get<long long>() != sum) return fail("the page's pixels are not the view's");
    } catch (const std::exception& e) {
        return fail(std::string("DevTools: ") + e.what());
    }
    kids.close_browser();
    ::kill(run, SIGTERM);
    while (!late() && waitpid(run, &status, WNOHANG) == 0) std::this_thread::sleep_for(50ms);
    if (late()) return fail("tvvr explore did not end on SIGTERM");
    kids.server_reaped = true;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 128 + SIGTERM)
        return fail("tvvr explore did not exit 143 on SIGTERM: " + slurp(tmp / "explore.log"));
    std::printf("explore_check: passed\n");
    return 0;
}
