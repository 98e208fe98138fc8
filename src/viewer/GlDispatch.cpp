#include "gisfluid/viewer/GlDispatch.h"

#include <osg/GL>
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>

namespace gisfluid::viewer {
namespace {

/// Mesa's libglapi (loaded with libOSMesa), found at run time: where it is absent there is no
/// table to set (and the linked calls are not libOSMesa's).
struct Glapi {
    unsigned (*tableSize)() = nullptr;
    const char* (*procName)(unsigned) = nullptr;
    void* (*newNopTable)(unsigned) = nullptr;
    void (*setDispatch)(void*) = nullptr;
    void* (*getDispatch)() = nullptr;
    Glapi() {
        tableSize = reinterpret_cast<unsigned (*)()>(dlsym(RTLD_DEFAULT, "_glapi_get_dispatch_table_size"));
        procName = reinterpret_cast<const char* (*)(unsigned)>(dlsym(RTLD_DEFAULT, "_glapi_get_proc_name"));
        newNopTable = reinterpret_cast<void* (*)(unsigned)>(dlsym(RTLD_DEFAULT, "_glapi_new_nop_table"));
        setDispatch = reinterpret_cast<void (*)(void*)>(dlsym(RTLD_DEFAULT, "_glapi_set_dispatch"));
        getDispatch = reinterpret_cast<void* (*)()>(dlsym(RTLD_DEFAULT, "_glapi_get_dispatch"));
    }
    bool present() const { return tableSize && procName && newNopTable && setDispatch && getDispatch; }
};

const Glapi& glapi() {
    static const Glapi g;
    return g;
}

using GetStringFn = const GLubyte* (*)(GLenum);

std::string rendererOf(GetStringFn getString) {
    const GLubyte* r = getString ? getString(GL_RENDERER) : nullptr;
    return r ? reinterpret_cast<const char*>(r) : "";
}

}  // namespace

bool glForwardingForced() {
    const char* v = std::getenv("GISFLUID_GL_FORWARD");
    return v && std::strcmp(v, "1") == 0;
}

std::string linkedGlRenderer() {
    const GLubyte* r = glGetString(GL_RENDERER);
    return r ? reinterpret_cast<const char*>(r) : "";
}

GlForwarding::Outcome GlForwarding::install(GlProcAddress proc, const char* procName, bool force) {
    release();
    m_how.clear();
    m_reason.clear();
    const auto ownGetString = reinterpret_cast<GetStringFn>(proc("glGetString"));
    if (!ownGetString) {
        m_renderer.clear();
        m_reason = std::string(procName) + " gives no glGetString: the context's renderer cannot be checked";
        return m_outcome = Outcome::Impossible;
    }
    m_renderer = rendererOf(ownGetString);
    const std::string linked = linkedGlRenderer();
    if (linked == m_renderer && !force) return m_outcome = Outcome::NotNeeded;
    const Glapi& g = glapi();
    if (!g.present()) {
        m_reason = "Mesa's libglapi is not there to forward them";
        return m_outcome = linked == m_renderer ? Outcome::NotNeeded : Outcome::Impossible;
    }
    const unsigned n = g.tableSize();
    void** const was = static_cast<void**>(g.getDispatch());
    // Do the context's own entry points dispatch through libglapi themselves? With a no-op table
    // set, its glGetString answers only when they do not.
    void* nop = g.newNopTable(n);
    g.setDispatch(nop);
    const bool independent = !m_renderer.empty() && rendererOf(ownGetString) == m_renderer;
    g.setDispatch(was);
    std::free(nop);
    void** table = static_cast<void**>(g.newNopTable(n));
    unsigned filled = 0;
    if (independent) {
        std::string name;
        for (unsigned i = 0; i < n; ++i) {
            // libglapi names its entries without the prefix ("GetString"); GetProcAddress wants
            // it (glvnd answers any name with a stub of its own, which would reach nothing)
            const char* bare = g.procName(i);
            if (!bare) continue;
            name = std::strncmp(bare, "gl", 2) == 0 ? bare : std::string("gl") + bare;
            if (void* f = proc(name.c_str())) {
                table[i] = f;
                ++filled;
            }
        }
        m_how = std::to_string(filled) + " of " + std::to_string(n) + " entries from " + procName;
    } else if (linked == m_renderer && was) {
        // forced on a context that set libglapi's table itself (Mesa): a copy of that table
        for (unsigned i = 0; i < n; ++i) table[i] = was[i];
        filled = n;
        m_how = "a copy of the context's own libglapi table (" + std::to_string(n) + " entries; " + procName +
                "'s entries dispatch through libglapi themselves)";
    } else {
        std::free(table);
        m_reason = std::string("the context's own entry points (") + procName +
                   ") dispatch through libglapi themselves, whose table is not this context's";
        return m_outcome = Outcome::Impossible;
    }
    m_table = table;
    g.setDispatch(table);
    const std::string through = linkedGlRenderer();
    if (through != m_renderer) {
        m_reason = "they see '" + through + "' even through a forwarding table";
        g.setDispatch(was);
        release();
        return m_outcome = Outcome::Impossible;
    }
    return m_outcome = Outcome::Forwarded;
}

bool GlForwarding::apply() {
    if (!m_table) return false;
    const Glapi& g = glapi();
    if (g.getDispatch() == m_table) return false;
    g.setDispatch(m_table);
    return true;
}

bool GlForwarding::current() const { return m_table && glapi().getDispatch() == m_table; }

void GlForwarding::release() {
    if (!m_table) return;
    const Glapi& g = glapi();
    if (g.getDispatch() == m_table) g.setDispatch(nullptr);  // libglapi's no-op table again
    std::free(m_table);
    m_table = nullptr;
}

}  // namespace gisfluid::viewer
