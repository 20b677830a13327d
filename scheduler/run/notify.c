/* run/notify.c: webhook notifications over libcurl (see run/notify.h). */
#include "notify.h"

#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <stdio.h>
#include <stdlib.h>

static size_t discard(char *p, size_t size, size_t n, void *arg)
{
    (void)p;
    (void)arg;
    return size * n;
}

int gp_notify_post(const char *url, const char *text, char *err, size_t errlen)
{
    static int curl_ready;
    if (!curl_ready && curl_global_init(CURL_GLOBAL_DEFAULT) != 0) {
        snprintf(err, errlen, "cannot initialise libcurl");
        return -1;
    }
    curl_ready = 1;
    cJSON *doc = cJSON_CreateObject();
    char *body = doc && cJSON_AddStringToObject(doc, "text", text) ? cJSON_PrintUnformatted(doc)
                                                                    : NULL;
    cJSON_Delete(doc);
    CURL *h = body ? curl_easy_init() : NULL;
    if (!h) {
        snprintf(err, errlen, "out of memory");
        free(body);
        return -1;
    }
    struct curl_slist *hd = curl_slist_append(NULL, "Content-Type: application/json");
    char curl_err[CURL_ERROR_SIZE] = "";
    curl_easy_setopt(h, CURLOPT_URL, url);
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, hd);
    curl_easy_setopt(h, CURLOPT_POSTFIELDS, body);
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, discard);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, curl_err);
    curl_easy_setopt(h, CURLOPT_TIMEOUT, GP_NOTIFY_SECONDS);
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
    CURLcode rc = curl_easy_perform(h);
    long status = 0;
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &status);
    curl_slist_free_all(hd);
    curl_easy_cleanup(h);
    free(body);
    if (rc != CURLE_OK) {
        snprintf(err, errlen, "%s", curl_err[0] ? curl_err : curl_easy_strerror(rc));
        return -1;
    }
    if (status < 200 || status > 299) {
        snprintf(err, errlen, "the server answered HTTP %ld", status);
        return -1;
    }
    return 0;
}
