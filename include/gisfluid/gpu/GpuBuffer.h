#pragma once
/// @file GpuBuffer.h
/// A shader storage buffer that frees itself, with typed upload and read-back.
#include <algorithm>
#include <cstddef>
#include <vector>

#include "gisfluid/gpu/GlApi.h"

namespace gisfluid::gpu {

class GpuBuffer {
public:
    GpuBuffer() = default;
    explicit GpuBuffer(const GlApi& gl) : m_gl(&gl) {}
    ~GpuBuffer() { release(); }
    GpuBuffer(GpuBuffer&& o) noexcept { *this = std::move(o); }
    GpuBuffer& operator=(GpuBuffer&& o) noexcept {
        if (this != &o) {
            release();
            m_gl = o.m_gl; m_id = o.m_id; m_bytes = o.m_bytes;
            o.m_id = 0; o.m_bytes = 0;
        }
        return *this;
    }
    GpuBuffer(const GpuBuffer&) = delete;
    GpuBuffer& operator=(const GpuBuffer&) = delete;

    /// Makes room for `bytes` (contents undefined after a growth); never shrinks.
    void reserve(std::size_t bytes) {
        if (bytes <= m_bytes && m_id) return;
        release();
        m_gl->CreateBuffers(1, &m_id);
        m_bytes = bytes > 0 ? bytes : 4;
        m_gl->NamedBufferData(m_id, GLsizeiptr(m_bytes), nullptr, GL_DYNAMIC_COPY);
    }
    /// Makes room for `bytes`, keeping the contents (a copy on the GPU into a new buffer of at
    /// least twice the size, so n appends cost O(n) copies in all); never shrinks.
    void grow(std::size_t bytes) {
        if (bytes <= m_bytes && m_id) return;
        const std::size_t keep = m_id ? m_bytes : 0, size = std::max({bytes, 2 * m_bytes, std::size_t(4)});
        GLuint id = 0;
        m_gl->CreateBuffers(1, &id);
        m_gl->NamedBufferData(id, GLsizeiptr(size), nullptr, GL_DYNAMIC_COPY);
        if (keep) m_gl->CopyNamedBufferSubData(m_id, id, 0, 0, GLsizeiptr(keep));
        release();
        m_id = id;
        m_bytes = size;
    }
    /// Writes count values at element `first` (the buffer must hold first + count of them).
    template <class T>
    void uploadAt(std::size_t first, const T* data, std::size_t count) {
        if (count) m_gl->NamedBufferSubData(m_id, GLintptr(first * sizeof(T)), GLsizeiptr(count * sizeof(T)), data);
    }
    template <class T>
    void upload(const T* data, std::size_t count) {
        reserve(count * sizeof(T));
        if (count) m_gl->NamedBufferSubData(m_id, 0, GLsizeiptr(count * sizeof(T)), data);
    }
    template <class T>
    void download(std::vector<T>& out, std::size_t count) const {
        out.resize(count);
        if (count) m_gl->GetNamedBufferSubData(m_id, 0, GLsizeiptr(count * sizeof(T)), out.data());
    }
    /// Makes room for `bytes` and sets the whole buffer to zero.
    void zero(std::size_t bytes) {
        reserve(bytes);
        const unsigned zero = 0;
        m_gl->ClearNamedBufferData(m_id, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    }
    void bind(GLuint binding) const { m_gl->BindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, m_id); }
    GLuint id() const { return m_id; }
    std::size_t bytes() const { return m_bytes; }

private:
    void release() {
        if (m_id) m_gl->DeleteBuffers(1, &m_id);
        m_id = 0;
        m_bytes = 0;
    }
    const GlApi* m_gl = nullptr;
    GLuint m_id = 0;
    std::size_t m_bytes = 0;
};

}  // namespace gisfluid::gpu
