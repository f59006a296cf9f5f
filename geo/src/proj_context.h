// PROJ's objects for this module: a context per thread (a PJ is not thread-safe: it belongs to
// the context it was made in) and an owning handle.
#pragma once

#include <proj.h>

#include <memory>
#include <string>

namespace terrain::geo {

struct ProjDestroy {
    void operator()(PJ* object) const { proj_destroy(object); }
};
using ProjObject = std::unique_ptr<PJ, ProjDestroy>;

class ProjContext {
  public:
    ProjContext();
    ~ProjContext();
    ProjContext(const ProjContext&) = delete;
    ProjContext& operator=(const ProjContext&) = delete;

    [[nodiscard]] PJ_CONTEXT* get() const { return context_; }
    // A CRS from WKT, "AUTHORITY:CODE" or a PROJ string ("+type=crs" added when missing).
    // Throws FrameError naming `text` when PROJ cannot read it or it is not a CRS.
    [[nodiscard]] ProjObject CreateCrs(const std::string& text) const;
    // PROJ's last error on this context, as text.
    [[nodiscard]] std::string LastError() const;

  private:
    PJ_CONTEXT* context_;
};

// This thread's context, created on first use and destroyed when the thread ends.
[[nodiscard]] ProjContext& ThisThreadContext();

}  // namespace terrain::geo
