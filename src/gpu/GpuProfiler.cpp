#include "gisfluid/gpu/GpuProfiler.h"
#include "gisfluid/gpu/SoftwareRenderer.h"

namespace gisfluid::gpu {
namespace {
constexpr GLsizei kPoolGrowth = 64;  // queries made at once when the pool runs dry
}

void GpuProfiler::readLimits() {
    if (m_limitsRead) return;
    m_limitsRead = true;
    GLint bits = 0;
    m_gl->GetQueryiv(GL_TIMESTAMP, GL_QUERY_COUNTER_BITS, &bits);
    m_bits = bits;
    const GLubyte* r = m_gl->GetString(GL_RENDERER);
    const std::string renderer = r ? reinterpret_cast<const char*>(r) : "";
    m_waitsForEachPass = isSoftwareRenderer(renderer);
    if (m_bits <= 0)
        m_why = "the context's GL_TIMESTAMP counter has " + std::to_string(m_bits) +
                " bits (GL_QUERY_COUNTER_BITS): it keeps no GPU time";
}

bool GpuProfiler::available() {
    readLimits();
    return m_bits > 0;
}

const std::string& GpuProfiler::unavailableReason() {
    readLimits();
    return m_why;
}

int GpuProfiler::counterBits() {
    readLimits();
    return m_bits;
}

bool GpuProfiler::waitsForEachPass() {
    readLimits();
    return m_waitsForEachPass;
}

bool GpuProfiler::enable(bool on) {
    m_enabled = on && available();
    return m_enabled;
}

GLuint GpuProfiler::take() {
    if (m_free.empty()) {
        GLuint made[kPoolGrowth];
        m_gl->GenQueries(kPoolGrowth, made);
        m_free.assign(made, made + kPoolGrowth);
    }
    const GLuint q = m_free.back();
    m_free.pop_back();
    return q;
}

GpuProfiler::Open GpuProfiler::open(const char* pass) {
    Open o;
    if (!m_enabled) return o;
    const std::string name(pass);
    auto it = m_index.find(name);
    if (it == m_index.end()) {
        it = m_index.emplace(name, int(m_passes.size())).first;
        m_passes.push_back(PassTime{name, 0.0, 0});
    }
    o.pass = it->second;
    o.start = take();
    // GL 4.5 core, 4.3: the timestamp is recorded once every command before it has completed
    // (a software renderer: when the glFinish after it makes it so, waitsForEachPass())
    m_gl->QueryCounter(o.start, GL_TIMESTAMP);
    if (m_waitsForEachPass) m_gl->Finish();
    return o;
}

void GpuProfiler::close(const Open& o) {
    if (o.pass < 0) return;
    const GLuint end = take();
    m_gl->QueryCounter(end, GL_TIMESTAMP);
    if (m_waitsForEachPass) m_gl->Finish();
    m_pending.push_back(Interval{o.pass, o.start, end});
    if (++m_sincePoll >= kPollEvery) poll();
}

void GpuProfiler::resolve(const Interval& it) {
    GLuint64 t0 = 0, t1 = 0;
    m_gl->GetQueryObjectui64v(it.start, GL_QUERY_RESULT, &t0);
    m_gl->GetQueryObjectui64v(it.end, GL_QUERY_RESULT, &t1);
    PassTime& p = m_passes[std::size_t(it.pass)];
    // a counter of fewer than 64 bits may wrap between the two; the difference modulo 2^bits
    // is the interval then
    GLuint64 d = t1 - t0;
    if (m_bits > 0 && m_bits < 64) d &= (GLuint64(1) << m_bits) - 1;
    p.ms += double(d) * 1e-6;
    ++p.calls;
    m_free.push_back(it.start);
    m_free.push_back(it.end);
}

void GpuProfiler::poll() {
    m_sincePoll = 0;
    // the intervals complete in the order they were issued: the first one not available ends
    // the read
    while (!m_pending.empty()) {
        GLuint64 ready = 0;
        m_gl->GetQueryObjectui64v(m_pending.front().end, GL_QUERY_RESULT_AVAILABLE, &ready);
        if (!ready) break;
        resolve(m_pending.front());
        m_pending.pop_front();
    }
}

void GpuProfiler::collect() {
    m_sincePoll = 0;
    while (!m_pending.empty()) {
        resolve(m_pending.front());  // GL_QUERY_RESULT waits for it
        m_pending.pop_front();
    }
}

std::vector<PassTime> GpuProfiler::totals() const {
    std::vector<PassTime> out;
    for (const PassTime& p : m_passes)
        if (p.calls > 0) out.push_back(p);
    return out;
}

double GpuProfiler::totalMs() const {
    double s = 0.0;
    for (const PassTime& p : m_passes) s += p.ms;
    return s;
}

void GpuProfiler::reset() {
    for (const Interval& it : m_pending) {
        m_free.push_back(it.start);
        m_free.push_back(it.end);
    }
    m_pending.clear();
    m_sincePoll = 0;
    m_index.clear();
    m_passes.clear();
}

}  // namespace gisfluid::gpu
