#include "transport.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

int Milliseconds(uint32_t seconds) {
    return seconds == 0 ? 0 : static_cast<int>(std::min<uint64_t>(seconds * 1000ull, INT32_MAX));
}

std::string OpenSslError() {
    const unsigned long code = ERR_get_error();
    if (code == 0) return "no PEM data";
    char text[256];
    ERR_error_string_n(code, text, sizeof text);
    ERR_clear_error();
    return text;
}

using Bio = std::unique_ptr<BIO, decltype(&BIO_free)>;
using Certificate = std::unique_ptr<X509, decltype(&X509_free)>;
using Key = std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)>;

Bio MemoryBio(const std::string& pem) {
    return {BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())), &BIO_free};
}

// The first certificate of `pem`, checked to be a certificate and valid now.
Certificate CheckCertificate(const std::string& pem, const std::string& path) {
    Bio bio = MemoryBio(pem);
    Certificate cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr), &X509_free);
    if (!cert) {
        throw std::runtime_error(path + ": not a PEM certificate (" + OpenSslError() + ")");
    }
    if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0) {
        throw std::runtime_error(path + ": the certificate has expired");
    }
    if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0) {
        throw std::runtime_error(path + ": the certificate is not valid yet");
    }
    return cert;
}

}  // namespace

std::string ReadCredentialFile(const std::string& path, const char* what) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
        throw std::runtime_error(EscapeForMessage(path) + ": cannot read the " + what +
                                 " (no such regular file)");
    }
    std::ifstream file(path, std::ios::binary);
    std::stringstream bytes;
    bytes << file.rdbuf();
    if (!file) throw std::runtime_error(EscapeForMessage(path) + ": cannot read the " + what);
    return bytes.str();
}

std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(const TlsConfig& tls) {
    if (!tls.enabled()) return grpc::InsecureServerCredentials();
    const std::string cert_pem = ReadCredentialFile(tls.cert_file, "TLS certificate");
    const std::string key_pem = ReadCredentialFile(tls.key_file, "TLS private key");
    const Certificate cert = CheckCertificate(cert_pem, EscapeForMessage(tls.cert_file));
    {
        Bio bio = MemoryBio(key_pem);
        const Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr),
                      &EVP_PKEY_free);
        if (!key) {
            throw std::runtime_error(EscapeForMessage(tls.key_file) +
                                     ": not a PEM private key, or one with a passphrase (" +
                                     OpenSslError() + ")");
        }
        if (X509_check_private_key(cert.get(), key.get()) != 1) {
            ERR_clear_error();
            throw std::runtime_error(EscapeForMessage(tls.key_file) +
                                     ": the private key does not match the certificate " +
                                     EscapeForMessage(tls.cert_file));
        }
    }
    grpc::SslServerCredentialsOptions options(
        tls.client_ca_file.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                   : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    if (!tls.client_ca_file.empty()) {
        options.pem_root_certs = ReadCredentialFile(tls.client_ca_file, "client CA certificates");
        CheckCertificate(options.pem_root_certs, EscapeForMessage(tls.client_ca_file));
    }
    options.pem_key_cert_pairs.push_back({key_pem, cert_pem});
    return grpc::SslServerCredentials(options);
}

void ApplyTransportLimits(grpc::ServerBuilder& builder, const ServerConfig& config) {
    const ConnectionLimits& c = config.connections;
    builder.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
    builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
    if (c.handshake_timeout_seconds != 0) {
        builder.AddChannelArgument(GRPC_ARG_SERVER_HANDSHAKE_TIMEOUT_MS,
                                   Milliseconds(c.handshake_timeout_seconds));
    }
    if (c.max_connection_idle_seconds != 0) {
        builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS,
                                   Milliseconds(c.max_connection_idle_seconds));
    }
    if (c.max_connection_age_seconds != 0) {
        builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS,
                                   Milliseconds(c.max_connection_age_seconds));
        builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                                   Milliseconds(c.max_connection_age_grace_seconds));
    }
    if (c.keepalive_seconds != 0) {
        // Pings idle connections too, so a peer that vanished (no FIN) is found and its streams
        // and sessions freed.
        builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, Milliseconds(c.keepalive_seconds));
        builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                                   Milliseconds(c.keepalive_timeout_seconds));
        builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
    }
    // Enforcement: a client pinging more often than this gets GOAWAY (too_many_pings) after two
    // strikes, so pings cannot be used to keep the server busy.
    builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
                               Milliseconds(c.min_client_ping_seconds));
    builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 2);
}

}  // namespace terrain::server
